# Google Benchmark suite: built by default, never run by the tests (docs/benchmarks.md).
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS bench_sources)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE impactkit::proofs_checks impactkit::analysis impactkit::core
    impactkit::laws benchmark::benchmark impactkit_warnings)
endforeach()
add_subdirectory(peers)  # Siconos side by side (benchmarks/peers/README.md): only if Siconos is found
