# libFuzzer targets (clang, -DIMPACTKIT_FUZZ=ON). Each runs under ctest for a bounded time
# (IMPACTKIT_FUZZ_SECONDS, default 30) from its seed corpus; any crash, leak or sanitizer report
# fails the test. New inputs go to a scratch copy of the corpus, never into the source tree.
set(IMPACTKIT_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz target runs under ctest")
function(impactkit_add_fuzzer name corpus)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE impactkit::core impactkit_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz.${name}
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
            ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${name}>
            ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus} ${CMAKE_CURRENT_BINARY_DIR}/work_${name}
            ${IMPACTKIT_FUZZ_SECONDS})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 600)
endfunction()
impactkit_add_fuzzer(fuzz_system_file system_file)
impactkit_add_fuzzer(fuzz_event_log event_log)
