# Unit tests: one doctest binary, each test case registered with CTest under its name so
# the slow ones (validation*, slow*) can be left out with -E.
include(doctest)
# The doctest cases write scratch files under temp_directory_path(): one TMPDIR per build tree,
# so two checkouts (or a CI clone) testing at once do not share /tmp/mhbs_test.ckpt and the like.
# The folder is (re)made by a CTest fixture that every doctest case requires, so a cleaned build
# tree does not make temp_directory_path() throw.
set(MHBS_TEST_TMPDIR ${CMAKE_CURRENT_BINARY_DIR}/tmp)
add_test(NAME "setup: the doctest cases' scratch folder" COMMAND ${CMAKE_COMMAND} -E make_directory ${MHBS_TEST_TMPDIR})
set_tests_properties("setup: the doctest cases' scratch folder" PROPERTIES FIXTURES_SETUP test_tmpdir)
file(GLOB MHBS_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(mhbs_unit_tests ${MHBS_UNIT_TESTS})
target_link_libraries(mhbs_unit_tests PRIVATE mhbs_campaign doctest::doctest)
target_include_directories(mhbs_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(mhbs_unit_tests PRIVATE
  MHBS_BINARY="$<TARGET_FILE:mhbs>" MHBS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
# A case that cannot run here (an instruction set the CPU lacks) prints MHBS-SKIP: and is a
# CTest skip, not a pass. A CTest test whose filter runs no doctest case fails (MHBS_NO_CASE): a
# case name with a ';' was split by CMake into two tests that each ran nothing and passed.
set(MHBS_NO_CASE "test cases: +0 [|]")
doctest_discover_tests(mhbs_unit_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       PROPERTIES ENVIRONMENT "TMPDIR=${MHBS_TEST_TMPDIR}" FIXTURES_REQUIRED test_tmpdir
                                  SKIP_REGULAR_EXPRESSION "MHBS-SKIP:" FAIL_REGULAR_EXPRESSION "${MHBS_NO_CASE}")

file(GLOB MHBS_VALIDATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/validation/*.cpp)
if(MHBS_VALIDATION_TESTS)
  add_executable(mhbs_validation_tests ${MHBS_VALIDATION_TESTS})
  target_link_libraries(mhbs_validation_tests PRIVATE mhbs_campaign mhbs_tools doctest::doctest)
  target_include_directories(mhbs_validation_tests PRIVATE ${PROJECT_SOURCE_DIR}/include)
  target_compile_definitions(mhbs_validation_tests PRIVATE
    MHBS_BINARY="$<TARGET_FILE:mhbs>" MHBS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
  doctest_discover_tests(mhbs_validation_tests TEST_PREFIX "validation: "
                         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                         PROPERTIES ENVIRONMENT "TMPDIR=${MHBS_TEST_TMPDIR}" FIXTURES_REQUIRED test_tmpdir COST 50
                                    FAIL_REGULAR_EXPRESSION "${MHBS_NO_CASE}")
endif()

# Analysis scripts, run with the interpreter that has matplotlib.
add_test(NAME "analysis: plot_settling.py"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/plot_settling.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_plot_settling)
add_test(NAME "analysis: plot_cu.py"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/plot_cu.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_plot_cu)
add_test(NAME "analysis: plot_bonds.py"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/plot_bonds.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_plot_bonds)
add_test(NAME "analysis: plot_dissociation.py"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/plot_dissociation.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_plot_dissociation)
add_test(NAME "analysis: plot_consolidation.py"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/plot_consolidation.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_plot_consolidation)

# The smoke campaign: runner, manifest, kill and resume, a failed case, fits (about a minute).
add_test(NAME "campaign: smoke campaign killed, resumed, fitted"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/smoke.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/campaign_smoke)
set_tests_properties("campaign: smoke campaign killed, resumed, fitted" PROPERTIES FIXTURES_SETUP smoke_campaign)
# Finished cases kept in a store outside the campaign folder outlive it (~35 s).
add_test(NAME "campaign: finished cases stored outside the folder outlive it (analysis/store_campaign.sh)"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/store.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/campaign_store)
set_tests_properties("campaign: finished cases stored outside the folder outlive it (analysis/store_campaign.sh)"
                     PROPERTIES FIXTURES_REQUIRED smoke_campaign)
# A binary rebuilt while a campaign runs: no further case from the old process, resumed (~25 s).
add_test(NAME "campaign: a binary replaced mid-campaign starts no further case, the rerun continues"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/rebuilt_binary.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/campaign_rebuilt_binary)
# A base config edited between two runs of a campaign: refused naming the key (~10 s).
add_test(NAME "campaign: a rerun after the base config changed a value is refused, naming the key"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/base_changed.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/campaign_base_changed)
# An ensemble: 2 samples x 2 cases, means and standard errors, resume, bad sample counts (~1 min).
add_test(NAME "campaign: ensemble of 2 samples, means and standard errors, resumed"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/ensemble.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/campaign_ensemble)
# mhbs calibrate: bad files refused naming the key (seconds); the synthetic check with a known
# answer, interrupted and resumed, its report rendered (docs/calibration/README.md §1, ~3 min).
add_test(NAME "calibrate: bad calibration files are refused naming the key"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/calibrate/bad_input.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/calibrate_bad_input)
add_test(NAME "campaign: mhbs calibrate recovers known parameters (synthetic check), interrupted and resumed"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/calibrate/synthetic.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/calibrate_synthetic)
set_tests_properties("campaign: mhbs calibrate recovers known parameters (synthetic check), interrupted and resumed"
                     PROPERTIES COST 187)
# SIGINT at a known step of a short physical-time dissociation run (~10 s).
add_test(NAME "io: Ctrl-C stops a run at a checkpoint, keeps its outputs, exits 130; --restart finishes it bit for bit"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/interrupt.sh $<TARGET_FILE:mhbs> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/io_interrupt)
# A sample preparation stopped after a layer, between stages and by SIGINT, then --restart:
# the uninterrupted run's sample.ckpt byte for byte (~5 s).
add_test(NAME "io: a stopped sample preparation continues with --restart to the same sample, byte for byte"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/prep_restart.sh $<TARGET_FILE:mhbs> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/io_prep_restart)
# A CU run stopped late in its shear and restarted: the whole run's wall time and split (~5 s).
add_test(NAME "io: a restarted run reports the whole run's wall time and split, not only the part after the restart"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/restart_split.sh $<TARGET_FILE:mhbs> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/io_restart_split)
# The same stopped at 12 % of a 15 % test (~1 min idle, 3 beside two runs): the restart's grid is the shear start's until
# the checkpoint loads, and it must not warn from that grid.
add_test(NAME "io: slow: a CU run restarted late in its shear (12 %) continues identically and warns of nothing the run did not have"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/restart_split.sh $<TARGET_FILE:mhbs> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/io_restart_late 0.15)
# Binary, zlib and ASCII VTK of a small CU run read back by VTK 9 (python3-vtk9), identical (~30 s).
add_test(NAME "io: VTK files in 3 formats read back by a real VTK reader"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/vtk_read.sh $<TARGET_FILE:mhbs> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/io_vtk)
set_tests_properties("io: VTK files in 3 formats read back by a real VTK reader" PROPERTIES SKIP_RETURN_CODE 77)
# Every shipped scene config, campaign and study file dry-runs (campaigns with the case count they imply; seconds).
add_test(NAME "campaign: every shipped config, campaign and study file dry-runs"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/shipped_dry_run.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/campaign_shipped_dry_run)
add_test(NAME "arch: no producer piped into grep -q in a pipefail shell script (SIGPIPE fails it at random)"
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/arch/shell_pipes.py ${PROJECT_SOURCE_DIR})
add_test(NAME "arch: app and campaign include no module below the scenes (module arrows that skip levels)"
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/arch/module_arrows.py ${PROJECT_SOURCE_DIR})
add_test(NAME "analysis: no committed result names a machine path (docs/, README.md)"
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/analysis/no_machine_paths.py ${PROJECT_SOURCE_DIR})
add_test(NAME "docs: every relative link in README.md and docs/ names a file of the repository"
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/analysis/doc_links.py ${PROJECT_SOURCE_DIR})
add_test(NAME "analysis: findings verdicts on synthetic ensembles"
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/analysis/findings_test.py ${PROJECT_SOURCE_DIR})
add_test(NAME "campaign: study on an ensemble of 2 samples, paired errors with standard errors"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign/study_ensemble.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/campaign_study_ensemble)
add_test(NAME "analysis: report.py on the smoke campaign"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/report.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/campaign_smoke/c ${CMAKE_CURRENT_BINARY_DIR}/analysis_report)
set_tests_properties("analysis: report.py on the smoke campaign" PROPERTIES FIXTURES_REQUIRED smoke_campaign)

# COST: the longest tests (seconds measured in CI, 2 cores) start first, so that the suite does
# not end on one of them alone (a fresh build has no CTest cost data; our names with spaces
# defeat it anyway). The validation tests (COST 50) go before the unit tests.
# Slurm: a single-node cluster started from Debian's slurm-wlm and munge (as root), the smoke
# campaign through sbatch. Fails, saying why, where Slurm cannot be started.
add_test(NAME "slurm: smoke campaign through a single-node Slurm cluster"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_campaign.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/slurm_campaign)
set_tests_properties("slurm: smoke campaign through a single-node Slurm cluster" PROPERTIES TIMEOUT 1500 COST 220)
add_test(NAME "analysis: plot_study.py on a tiny settling study"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/plot_study.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_plot_study)
add_test(NAME "analysis: a switch variant paired with its base by sample seed (compare script)"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/compare_campaigns.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_compare_campaigns)
add_test(NAME "analysis: report.py puts switch variants into an existing report.html"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/report_splice.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_report_splice)
add_test(NAME "analysis: mhbs fit refits the published Table 1 folder (and with porosity in eq. 30)"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/fit_published.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_fit_published)
add_test(NAME "analysis: rate/summarise.py paired differences"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/rate_summarise.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_rate_summarise)
add_test(NAME "analysis: reconcile/score.py design arithmetic: the registered 2^(6-2), planted effects, t95, z, misfit, best run"
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/analysis/score_test.py ${PROJECT_SOURCE_DIR})
add_test(NAME "analysis: reconcile/cascade.py the registered verdict: converged, biased, not resolved, incomplete"
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/analysis/cascade_test.py ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_cascade)
add_test(NAME "analysis: reconcile/findings_table.py old against new verdicts, finding by finding"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/findings_table.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_findings_table)
add_test(NAME "analysis: dissociation/followup.py regenerates its page from the published runs, which followup.sh skips"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/followup.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_followup)
add_test(NAME "analysis: rate/runs_table.py one row per run, sigma_3' and bonds at peak"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analysis/runs_table.sh $<TARGET_FILE:mhbs>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/analysis_runs_table)

# Golden regression tests (tests/regression/cases.toml against golden/): "regression: <case>".
add_executable(mhbs_regression_tests regression/main.cpp regression/test_regression.cpp)
target_link_libraries(mhbs_regression_tests PRIVATE doctest::doctest tomlplusplus::tomlplusplus
                      nlohmann_json::nlohmann_json)
target_compile_definitions(mhbs_regression_tests PRIVATE
  MHBS_BINARY="$<TARGET_FILE:mhbs>" MHBS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MHBS_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(mhbs_regression_tests mhbs)
doctest_discover_tests(mhbs_regression_tests TEST_PREFIX "regression: "
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       PROPERTIES ENVIRONMENT "TMPDIR=${MHBS_TEST_TMPDIR}" FIXTURES_REQUIRED test_tmpdir
                                  FAIL_REGULAR_EXPRESSION "${MHBS_NO_CASE}")

# LAMMPS (Debian's lammps) runs `mhbs bench dem --write-lammps`'s state as the same problem:
# every grain kept, the same starting kinetic energy, at two sizes.
add_test(NAME "bench: slow: LAMMPS runs the written state at 1 500 and 6 000 disks, every grain kept"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench/lammps_state.sh $<TARGET_FILE:mhbs> ${CMAKE_CURRENT_BINARY_DIR}/bench_lammps)
set_tests_properties("bench: slow: LAMMPS runs the written state at 1 500 and 6 000 disks, every grain kept" PROPERTIES SKIP_RETURN_CODE 77 COST 86)
