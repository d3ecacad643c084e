#!/usr/bin/env bash
# mhbs developer entry point. On a fresh Debian 12 machine:
#   scripts/dev.sh run    install missing packages, build (Release, build/), run the default scene
#   scripts/dev.sh test   install missing packages, build, run the CTest suite; then build again with
#                         clang++ under the address and undefined-behaviour sanitizers (build-clang-asan/)
#                         and run the fast suite there. Extra args go to ctest on the first build only,
#                         and skip the second: e.g. scripts/dev.sh test -E "validation|slow|campaign|slurm")
#   scripts/dev.sh build  install and build only
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(cmake ninja-build g++ pkg-config
          libsundials-dev libsuitesparse-dev libeigen3-dev libgsl-dev doctest-dev
          libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libfmt-dev zlib1g-dev libnlopt-cxx-dev python3-matplotlib python3-numpy)
# only for the test suite: a real Slurm for the cluster backend, a real browser for the report,
# a real VTK reader for the binary VTK files; clang and its OpenMP for the second, sanitized build;
# LAMMPS for the benchmark state it must run
TEST_PACKAGES=(slurm-wlm munge chromium python3-vtk9 clang libomp-dev lammps)

install_missing() {
  local missing=()
  for p in "${PACKAGES[@]}" "$@"; do
    [[ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" == *"install ok installed"* ]] || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -eq 0 ]; then
    echo "dev.sh: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq "${missing[@]}" >/dev/null
  else
    echo "dev.sh: missing Debian packages. Install them with:" >&2
    echo "  sudo apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
}

build() {
  if [ ! -f build/build.ninja ]; then
    cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
  fi
  cmake --build build
}

cmd="${1:-}"
[ $# -gt 0 ] && shift
case "$cmd" in
  run)
    install_missing
    build
    # A short consolidated-undrained test: the reference conditions on a 1500-disk sample.
    build/mhbs run configs/cu_quick.toml --output runs/default --force "$@"
    if py=$(scripts/python-with-matplotlib); then
      "$py" analysis/plot_cu.py runs/default
    fi
    echo "dev.sh: results in runs/default (summary.json, timeseries.csv, particles.pvd, fluid.pvd, cu.png)"
    ;;
  test)
    install_missing "${TEST_PACKAGES[@]}"
    build
    # the packages are installed now: a test that needs one must not skip
    MHBS_REQUIRE_TEST_PACKAGES=1 ctest --test-dir build --output-on-failure -j2 "$@"
    if [ $# -eq 0 ]; then
      # The same code from another compiler, under ASan and UBSan (a leak, an out-of-bounds access
      # or undefined behaviour fails the test): the fast suite, goldens included, bit for bit.
      if [ ! -f build-clang-asan/build.ninja ]; then
        CC=clang CXX=clang++ cmake -S . -B build-clang-asan -G Ninja -DCMAKE_BUILD_TYPE=Release -DMHBS_SANITIZE=ON
      fi
      # the targets the fast suite runs (the validation tests are left out below)
      cmake --build build-clang-asan --target mhbs mhbs_unit_tests mhbs_regression_tests
      MHBS_REQUIRE_TEST_PACKAGES=1 ctest --test-dir build-clang-asan --output-on-failure -j2 \
        -E "validation|slow|campaign|slurm"
    fi
    ;;
  build)
    install_missing
    build
    ;;
  *)
    echo "usage: scripts/dev.sh run|test|build [args]" >&2
    exit 2
    ;;
esac
