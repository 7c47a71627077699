# Peer comparison (issue 5, docs/benchmarks.md): impactkit's double-mass master written against Siconos 4.4's
# C++ kernel. Built only when the kernel is found (scripts/setup --with-peers installs it); never a dependency
# of the toolkit: without Siconos this directory adds nothing and the build is unchanged.
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR})
find_package(SiconosKernel QUIET)
if(NOT SiconosKernel_FOUND)
  message(STATUS "benchmarks/peers: Siconos kernel not found, siconos_double_mass not built")
  return()
endif()
message(STATUS "benchmarks/peers: Siconos kernel found (${SiconosKernel_LIBRARY}), building siconos_double_mass")

add_executable(siconos_double_mass siconos_double_mass.cpp)
# C++17, not the project's C++20: Boost 1.74's uBLAS, which the Siconos headers use, calls
# std::allocator::construct, removed in C++20.
set_target_properties(siconos_double_mass PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(siconos_double_mass PRIVATE SiconosKernel::kernel Boost::boost impactkit_warnings)
