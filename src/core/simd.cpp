#include "mhbs/core/simd.hpp"

#include <atomic>
#include <cstdlib>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"

namespace mhbs::simd {
namespace {

VectorIsa from_environment() {
  const char* v = std::getenv("MHBS_DEM_SIMD");
  VectorIsa best = VectorIsa::Baseline;
  for (VectorIsa isa : {VectorIsa::Avx2, VectorIsa::Avx512})
    if (cpu_has(isa)) best = isa;
  if (!v || !*v) return best;
  for (VectorIsa isa : {VectorIsa::Baseline, VectorIsa::Avx2, VectorIsa::Avx512})
    if (isa_name(isa) == v) {
      if (!cpu_has(isa)) throw ConfigError(fmt::format("MHBS_DEM_SIMD = \"{}\", but this CPU has no {}; expected one of baseline, avx2, avx512 that it has, or unset", v, v));
      return isa;
    }
  throw ConfigError(fmt::format("MHBS_DEM_SIMD = \"{}\": expected \"baseline\", \"avx2\" or \"avx512\" (or unset: the best this CPU has)", v));
}

std::atomic<int>& current() {
  static std::atomic<int> isa{static_cast<int>(from_environment())};
  return isa;
}

}  // namespace

bool cpu_has(VectorIsa isa) {
#if MHBS_X86_64
  __builtin_cpu_init();  // needed if the first call runs before the constructors (GCC manual)
  switch (isa) {
    case VectorIsa::Baseline: return true;
    case VectorIsa::Avx2: return __builtin_cpu_supports("avx2");
    case VectorIsa::Avx512:  // the lane kernels' target: avx512f, avx512vl, avx512dq
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq");
  }
  return false;
#else
  return isa == VectorIsa::Baseline;  // the portable build only
#endif
}

VectorIsa vector_isa() { return static_cast<VectorIsa>(current().load(std::memory_order_relaxed)); }

void set_vector_isa(VectorIsa isa) {
  if (!cpu_has(isa)) throw ConfigError(fmt::format("this CPU has no {}", isa_name(isa)));
  current().store(static_cast<int>(isa), std::memory_order_relaxed);
}

std::string isa_name(VectorIsa isa) {
  switch (isa) {
    case VectorIsa::Avx2: return "avx2";
    case VectorIsa::Avx512: return "avx512";
    default: return "baseline";
  }
}

}  // namespace mhbs::simd
