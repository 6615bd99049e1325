include(GoogleTest)

add_executable(pathlab_tests
  renderer/accel_test.cpp
  renderer/adaptive_test.cpp
  renderer/bad_input_cli_test.cpp
  renderer/camera_test.cpp
  renderer/config_test.cpp
  renderer/emission_sample_test.cpp
  renderer/film_test.cpp
  renderer/light_sampling_test.cpp
  renderer/light_selection_test.cpp
  renderer/material_test.cpp
  renderer/registry_test.cpp
  renderer/render_test.cpp
  renderer/rng_test.cpp
  renderer/sampler_test.cpp
  renderer/sampling_test.cpp
  renderer/spherical_triangle_test.cpp
  renderer/quad_light_test.cpp
  renderer/scene_loader_test.cpp
  renderer/scenes_test.cpp
  renderer/algorithms/agreement_test.cpp
  renderer/algorithms/bdpt_test.cpp
  renderer/algorithms/bdpt_photons_test.cpp
  renderer/algorithms/furnace_test.cpp
  renderer/algorithms/guided_test.cpp
  renderer/algorithms/ladder_test.cpp
  renderer/algorithms/luminaire_test.cpp
  renderer/algorithms/sampler_render_test.cpp
  renderer/algorithms/sd_tree_test.cpp
  renderer/algorithms/splitting_test.cpp
  experiments/driver_test.cpp
  experiments/hardening_test.cpp
  experiments/light_choice_test.cpp
  experiments/preregistration_test.cpp
  experiments/metrics_test.cpp
  experiments/sharding_test.cpp
  extremes/extremes_test.cpp
  test_util.cpp)
target_link_libraries(pathlab_tests PRIVATE pathlab_renderer pathlab_experiments GTest::gtest GTest::gtest_main)
target_include_directories(pathlab_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(pathlab_tests PRIVATE
  PATHLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PATHLAB_BINARY="$<TARGET_FILE:pathlab>"
  PATHLAB_SANITIZED=$<BOOL:${PATHLAB_SANITIZE}>)
add_dependencies(pathlab_tests pathlab)
pathlab_precompile_headers(pathlab_tests <gtest/gtest.h>)
# Labels: `long` marks the large statistical renders (minutes each under the sanitizers, with no code that
# the faster tests of the same routines leave unexercised), `python` the tests whose code is Python. .ci/run
# leaves both out of the sanitizer run.
set(long_gtests
  *CornellBoxImageMeanAgrees* *EveryAlgorithmMatchesTheExactIrradiance* *BdptAgreementTest* *BdptLightEdgesAgreement*
  *BdptMirror* *ShadowRayAgreement* *RouletteQOf0_05And0_99* IndependentSamplerRender.VarianceAcrossSeeds*
  BdptPhotons.CornellMirror* Guided.AgreesWithV11OnEveryScene Guided.A512SquaredRenderStaysWithin256MB
  Guided.VarianceAcrossSeeds* Guided.EveryCombinationIsUnbiasedOnTheFurnace Guided.TheLearntGuideConvergesToTheIncidentRadianceBinByBin
  Bdpt.FurnaceGivesLeOverOneMinusA Bdpt.DensitiesIntegrateToOneOverAClosedScene
  BdptPhotons.MirroredFloor* Splitting.BothMethodsAreUnbiasedOnTheFurnaceAndTheBox)
list(JOIN long_gtests ":" long_filter)
gtest_discover_tests(pathlab_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     TEST_FILTER "-${long_filter}")
gtest_discover_tests(pathlab_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     TEST_FILTER "${long_filter}" PROPERTIES LABELS long)

# "No allocation in the sample loop": its own binary, whose counting operator new serves only it.
add_executable(pathlab_alloc_tests allocations/sample_loop_test.cpp)
target_link_libraries(pathlab_alloc_tests PRIVATE pathlab_renderer GTest::gtest GTest::gtest_main)
target_compile_definitions(pathlab_alloc_tests PRIVATE PATHLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(pathlab_alloc_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60)

# analysis/: the check against synthetic CSVs (it must fail where MIS is worse), and plot.
add_executable(pathlab_throwaway_tests experiments/throwaway_sampler_test.cpp test_util.cpp)
target_link_libraries(pathlab_throwaway_tests PRIVATE pathlab_renderer pathlab_experiments GTest::gtest GTest::gtest_main)
target_include_directories(pathlab_throwaway_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(pathlab_throwaway_tests PRIVATE
  PATHLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PATHLAB_BINARY="$<TARGET_FILE:pathlab>")
gtest_discover_tests(pathlab_throwaway_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS python)

if(TARGET pathlab_python)
  add_test(NAME python.module COMMAND /usr/bin/python3 -m unittest -v tests/python/test_module.py
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(python.module PROPERTIES LABELS python TIMEOUT 600
                       ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PATHLAB_EXE=$<TARGET_FILE:pathlab>")
endif()

# The analysis package's modules, one test file each (tests/analysis/test_MODULE.py).
file(GLOB ANALYSIS_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/analysis/test_*.py)
foreach(path ${ANALYSIS_UNIT_TESTS})
  get_filename_component(name ${path} NAME_WE)
  string(REGEX REPLACE "^test_" "" module ${name})
  add_test(NAME analysis.unit.${module} COMMAND /usr/bin/python3 -m unittest -v tests/analysis/test_${module}.py
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(analysis.unit.${module} PROPERTIES LABELS python)
endforeach()
# The committed results/ regenerate from their CSVs: check.txt and the cost tables, byte for byte.
add_test(NAME analysis.committed_results COMMAND /usr/bin/python3 tests/analysis/committed_results_test.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(analysis.committed_results PROPERTIES LABELS python)
# The regression check CI runs: the small fixed-seed experiment, its plots and report (--report), and
# `pathlab check`.
add_test(NAME analysis.check_experiment
         COMMAND bash -c "set -e; '$<TARGET_FILE:pathlab>' experiment configs/experiments/check.json --fresh --out '${CMAKE_BINARY_DIR}/check' --cache '${CMAKE_BINARY_DIR}/cache' --report; test -s '${CMAKE_BINARY_DIR}/check/report.html'; '$<TARGET_FILE:pathlab>' check '${CMAKE_BINARY_DIR}/check'"
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(analysis.check_experiment PROPERTIES TIMEOUT 600 LABELS long)

# The check's size: the demo's experiment with 5 experiment seeds passes the check every time.
add_test(NAME analysis.demo_seeds
         COMMAND bash tests/analysis/demo_seeds.sh $<TARGET_FILE:pathlab> ${CMAKE_BINARY_DIR}/demo-seeds
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(analysis.demo_seeds PROPERTIES TIMEOUT 900 FIXTURES_SETUP demo_outputs LABELS long)

# The report of the demo (seed 1's outputs) in a real headless Chromium over the DevTools protocol;
# screenshots go to report-screenshots/.
add_test(NAME report.browser
         COMMAND /usr/bin/python3 tests/report/report_test.py $<TARGET_FILE:pathlab> ${CMAKE_BINARY_DIR}/demo-seeds/demo-seed-1
                 ${CMAKE_BINARY_DIR}/report-screenshots
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(report.browser PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED demo_outputs LABELS python)

# The Slurm scale-out on a real single-node cluster started by the script (needs root; exit 77 skips).
add_test(NAME slurm.cluster COMMAND bash tests/slurm/cluster_test.sh $<TARGET_FILE:pathlab>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(slurm.cluster PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)

# The layers: renderer/ includes nothing from experiments/ or app/, experiments/ nothing from app/.
add_test(NAME layers.includes COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layers.cmake)

# The source's size limits (functions <= 60 lines, files <= 400, outside a named list of tables) and no import
# circle between python/pathlab and analysis/ (tests/style/).
add_test(NAME style.limits COMMAND /usr/bin/python3 tests/style/limits_test.py ${CMAKE_SOURCE_DIR}
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
add_test(NAME style.python_imports COMMAND /usr/bin/python3 tests/style/python_imports_test.py ${CMAKE_SOURCE_DIR}
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# `pathlab algorithms --params` prints a float key's default in the float's shortest form (the JSON holds it as
# the nearest double, 0.009999999776482582 for 0.01).
add_test(NAME cli.algorithms_params COMMAND $<TARGET_FILE:pathlab> algorithms --params)
set_tests_properties(cli.algorithms_params PROPERTIES PASS_REGULAR_EXPRESSION "sds_radius = 0\\.01\n"
                     FAIL_REGULAR_EXPRESSION "[0-9]\\.[0-9]*(99999|00000)[0-9]")

# The format docs name every key the scene and experiment loaders read.
add_test(NAME docs.formats COMMAND /usr/bin/python3 tests/docs/formats_test.py ${CMAKE_SOURCE_DIR}
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# Every figure the READMEs quote with its source beside it is its source's (tests/docs/figures_test.py).
add_test(NAME docs.figures COMMAND /usr/bin/python3 tests/docs/figures_test.py ${CMAKE_SOURCE_DIR}
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# The record `pathlab render` writes (FILE.json) has exactly the keys of its table in docs/render-files.md.
add_test(NAME docs.render_record COMMAND /usr/bin/python3 tests/docs/render_record_test.py ${CMAKE_SOURCE_DIR}
         $<TARGET_FILE:pathlab> WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# The scene files a script writes are its output (tests/docs/scene_scripts_test.py).
add_test(NAME docs.scene_scripts COMMAND /usr/bin/python3 tests/docs/scene_scripts_test.py ${CMAKE_SOURCE_DIR}
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# No link of the docs, the results READMEs or a scene's comment leaves the repository.
add_test(NAME docs.links COMMAND /usr/bin/python3 tests/docs/links_test.py ${CMAKE_SOURCE_DIR}
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# The fuzzers' dictionary (made from the sources by tests/fuzz/dictionary.py) holds the keys the formats gained
# after the fuzzers were written: extends, samplers, light_sampling, the bdpt keys, spp_scale, agreement, regions.
add_test(NAME fuzz.dictionary COMMAND /usr/bin/python3 tests/fuzz/dictionary.py --check
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# ctest starts the tests of highest COST first. On a fresh build (no timings from an earlier run) it would
# otherwise start them in the order above, the minutes-long experiments last, and one core would idle while
# they end: these estimates (seconds on a 2-core machine) make them start first, beside the short tests.
set_tests_properties(analysis.demo_seeds PROPERTIES COST 220)
set_tests_properties(analysis.check_experiment PROPERTIES COST 150)
set_tests_properties(analysis.committed_results PROPERTIES COST 80)
