# One fuzz target per parser hdrfilm owns (docs/reliability.md).
#
# HDRFILM_FUZZ=ON (clang; `make fuzz`): libFuzzer programs, target `fuzzers`.
# Otherwise: the same targets linked with replay.cpp, and a ctest test each
# that runs the seed corpus and the regression inputs (crashes found before),
# so every build -- the sanitizer build too -- keeps them fixed.
set(HDRFILM_FUZZ_TARGETS samples framestream image stats frames options)

if(HDRFILM_FUZZ)
  add_custom_target(fuzzers)
endif()
foreach(t ${HDRFILM_FUZZ_TARGETS})
  if(HDRFILM_FUZZ)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzzers fuzz_${t})
  else()
    add_executable(fuzz_${t} fuzz_${t}.cpp replay.cpp)
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    endif()
    add_test(NAME fuzz_corpus_${t} COMMAND fuzz_${t} ${inputs})
  endif()
  target_link_libraries(fuzz_${t} PRIVATE hdrfilm)
endforeach()
