find_package(GTest REQUIRED)
include(GoogleTest)

set(HDRFILM_TEST_CONFIG ${PROJECT_BINARY_DIR}/${HDRFILM_DATADIR}/ocio/config.ocio)

foreach(t algo channels color imageio nonfinite display dither tonemap bloom film samples filters
          framestream sequence)
  add_executable(test_${t} test_${t}.cpp)
  target_link_libraries(test_${t} PRIVATE hdrfilm GTest::gtest_main)
  target_compile_definitions(test_${t} PRIVATE
    HDRFILM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HDRFILM_TEST_CONFIG="${HDRFILM_TEST_CONFIG}")
  gtest_discover_tests(test_${t} DISCOVERY_TIMEOUT 60)
endforeach()
# test_imageio inflates PNG data itself, with zlib, and calls the library's
# own ZIP decoder for OpenEXR (lib/exr_zip.h) directly.
find_package(ZLIB REQUIRED)
target_link_libraries(test_imageio PRIVATE ZLIB::ZLIB)
target_include_directories(test_imageio PRIVATE ${PROJECT_SOURCE_DIR}/lib)

# The tools as a user runs them: pipes, files, bad input, exit codes.
add_test(NAME cli_tools
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_tools.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli_scale
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_scale.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli_samples
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_samples.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli_lowspp
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_lowspp.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})
add_test(NAME ocio_config_valid
         COMMAND bash -c "out=$(ociocheck --iconfig '${PROJECT_SOURCE_DIR}/ocio/config.ocio' 2>&1) && echo \"$out\" | tail -3 && echo \"$out\" | grep -q '^passed' && ! echo \"$out\" | grep -q ERROR")
add_test(NAME install_and_find_package
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_install.sh ${PROJECT_BINARY_DIR}
                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli_ocio
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_ocio.sh ${PROJECT_BINARY_DIR}/bin
                 ${PROJECT_SOURCE_DIR})
add_test(NAME cli_tonemap
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_tonemap.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli_shots
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_shots.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli_man
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_man.sh ${PROJECT_BINARY_DIR}
                      ${PROJECT_SOURCE_DIR})
# docs/examples/slurm against a real single-node Slurm that the test starts and
# stops (as root; exit 77, skipped, when it cannot start one and CI is unset).
add_test(NAME cli_slurm
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_slurm.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME cli_formats
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_formats.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli_channels
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_channels.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})
add_test(NAME cli_bad_input
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_bad_input.sh ${PROJECT_BINARY_DIR}/bin
                      ${PROJECT_SOURCE_DIR})

# The fuzz targets' corpora and regression inputs (tests/fuzz/).
add_subdirectory(fuzz)
