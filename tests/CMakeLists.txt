include(GoogleTest)

function(matfit_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main matfit_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE MATFIT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                             MATFIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             MATFIT_BINARY="$<TARGET_FILE:matfit>")
  # Named cases (test_util.h case_name) without the byte dumps of their parameters.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES)
endfunction()

matfit_test(core_test SOURCES core/color_test.cpp core/fast_math_test.cpp core/image_test.cpp core/json_reader_test.cpp
            core/rng_test.cpp core/parallel_test.cpp core/huge_pages_test.cpp
            DEPS matfit::core TBB::tbb)
matfit_test(scene_test SOURCES scene/camera_test.cpp scene/scene_io_test.cpp scene/mesh_io_test.cpp
            DEPS matfit::scene)
matfit_test(render_test SOURCES render/phong_test.cpp render/material_io_test.cpp render/bssrdf_test.cpp
            render/dipole_test.cpp render/single_scatter_test.cpp render/dipole_cache_test.cpp
            render/normal_map_test.cpp render/fuzz_regressions_test.cpp render/microfacet_test.cpp render/plastic_test.cpp
            DEPS matfit::render)
matfit_test(optim_test SOURCES optim/ga_test.cpp optim/local_test.cpp optim/evolution_test.cpp optim/scalar_test.cpp optim/trace_test.cpp
            DEPS matfit::optim)
matfit_test(fit_test SOURCES fit/parameter_space_test.cpp fit/fit_end_to_end_test.cpp fit/uncertainty_test.cpp DEPS matfit::fit)
matfit_test(export_test SOURCES export/conversions_test.cpp DEPS matfit::export)
# The exported pbrt-v4 and Mitsuba files: syntax, documented names, conversions by hand (Python's
# standard library only); then the round trip through Blender's Cycles where blender is installed
# (scripts/install-deps.sh --with-blender; skipped otherwise, as the quick start has no Blender).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME Export.FilesAreWellFormedWithHandComputedConversions
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/export/check_export_files.py $<TARGET_FILE:matfit>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/export/roundtrip.json)
add_test(NAME Export.BlenderRoundTripWithinTwoPercentLambertianThreePercentPlastic
         COMMAND ${PROJECT_SOURCE_DIR}/tools/blender_roundtrip.sh $<TARGET_FILE:matfit>
                 ${CMAKE_CURRENT_BINARY_DIR}/export-roundtrip 512 --assert)
set_tests_properties(Export.BlenderRoundTripWithinTwoPercentLambertianThreePercentPlastic PROPERTIES SKIP_RETURN_CODE 77)
matfit_test(cli_test SOURCES apps/cli_test.cpp DEPS matfit::core)
add_dependencies(cli_test matfit)

# Every fit's outputs, byte for byte, against the files recorded before the fit moved out of the
# CLI (tools/golden_fits.py; issue 15's "must not change"). Bit-identity holds for one build
# configuration, the one `make test` uses and the goldens were recorded with (Release, no
# sanitizers): a sanitizer build (RelWithDebInfo, -O2, instrumented) rounds differently in the last
# bits, so the test is not registered there.
if(CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT MATFIT_SANITIZE)
  add_test(NAME GoldenFits.EveryFitWritesWhatItWroteBeforeTheRefactor
           COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tools/golden_fits.py $<TARGET_FILE:matfit>)
endif()
matfit_test(fitting_test SOURCES fitting/fitting_test.cpp fitting/intervals_test.cpp DEPS matfit::study)
matfit_test(study_test SOURCES study/study_test.cpp DEPS matfit::study)

# The Python module (docs/python.md) with Debian's pytest: its calls against the CLI and known
# answers, and docs/python.md's worked example run as written.
if(MATFIT_BUILD_PYTHON)
  add_test(NAME Python.ModuleAndItsDocs
           COMMAND Python3::Interpreter -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.ModuleAndItsDocs PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MATFIT_SOURCE_DIR=${PROJECT_SOURCE_DIR};MATFIT_BINARY=$<TARGET_FILE:matfit>")
endif()

# The HTML report in Debian's chromium, headless (skipped without it: scripts/install-deps.sh
# --with-chromium, which .ci/run uses): no console error, every image decoded, no sideways scroll
# on a phone.
add_test(NAME Report.OpensInChromiumWithEveryImageAndNoConsoleError
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/report/check_report.py $<TARGET_FILE:matfit>)
set_tests_properties(Report.OpensInChromiumWithEveryImageAndNoConsoleError PROPERTIES SKIP_RETURN_CODE 77)
