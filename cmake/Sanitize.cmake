# HDRFILM_SANITIZE: a comma-separated list for -fsanitize= (for example
# "address,undefined"), applied to every target of the build -- the library,
# the tools, the tests and the fuzz targets.  `make test-sanitize` builds with
# it into its own folder and runs the whole ctest suite.
set(HDRFILM_SANITIZE "" CACHE STRING
    "Build with -fsanitize=<list>, e.g. address,undefined (empty: off)")

if(HDRFILM_SANITIZE)
  # -fno-sanitize-recover: a UBSan finding stops the program (UBSan's own
  # halt_on_error only applies to what was built recoverable).
  # -fno-omit-frame-pointer: whole stack traces in the reports.
  set(_hdrfilm_san -fsanitize=${HDRFILM_SANITIZE} -fno-sanitize-recover=all
                   -fno-omit-frame-pointer)
  add_compile_options(${_hdrfilm_san} -g)
  add_link_options(${_hdrfilm_san})
  message(STATUS "hdrfilm: sanitizers ${HDRFILM_SANITIZE}")
endif()

# HDRFILM_FUZZ: build the libFuzzer targets of tests/fuzz (clang only);
# everything else is built with -fsanitize=fuzzer-no-link so that libFuzzer
# sees the coverage of the library.  `make fuzz` sets it.
option(HDRFILM_FUZZ "Build tests/fuzz as libFuzzer targets (clang)" OFF)
if(HDRFILM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HDRFILM_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
