cmake_minimum_required(VERSION 3.22)
project(impactkit VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Verification-oriented toolkit for mechanical systems with impacts")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Shared libraries: a downstream project links impactkit::<module> without re-linking our private
# dependencies (yaml-cpp, SUNDIALS, Ipopt, ...).
set(BUILD_SHARED_LIBS ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(IMPACTKIT_BUILD_TESTS "Build the Boost.Test suite" ON)
option(IMPACTKIT_BUILD_BENCHMARKS "Build the Google Benchmark suite" ON)
option(IMPACTKIT_WARNINGS_AS_ERRORS "Treat warnings as errors" OFF)
option(IMPACTKIT_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(IMPACTKIT_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
option(IMPACTKIT_WITH_MPI "Let impactkit montecarlo spread trials over MPI ranks (OpenMPI)" OFF)

if(IMPACTKIT_SANITIZE)
  # Any report aborts the process, so a ctest run fails on the first finding.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Line tables are all a sanitizer report's stack trace needs; full debug info of the Eigen
  # templates costs a quarter of the sanitized tree's compile time (docs/benchmarks.md).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    add_compile_options(-gline-tables-only)
  endif()
endif()
# Code that checks and drives rather than computes is built with less optimisation than the
# libraries (laws, core, analysis, proofs_checks), which keep the tree's own level: the tests' own
# code at -O1 in Release; in the sanitized tree the tests' code and the CLI's (flag parsing,
# orchestration) at -O0, which keeps every sanitizer check at about half the compile time of -O2
# (docs/benchmarks.md, "Build time").
if(IMPACTKIT_SANITIZE)
  set(IMPACTKIT_CHECK_CODE_OPT -O0)
  set(IMPACTKIT_CLI_CODE_OPT -O0)
else()
  set(IMPACTKIT_CHECK_CODE_OPT $<$<CONFIG:Release>:-O1>)
  set(IMPACTKIT_CLI_CODE_OPT "")
endif()
if(IMPACTKIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "IMPACTKIT_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  # Coverage guidance is needed only in the code the fuzz targets run (laws and core, see
  # impactkit_add_library); the rest of the tree is built without it.
  set(IMPACTKIT_FUZZ_COVERAGE -fsanitize=fuzzer-no-link)
endif()

include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Dependencies: Debian packages only, found by CMake, never vendored.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only Boost.Math root finding and quadrature
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
if(IMPACTKIT_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)  # linked only by the plugin impactkit-mpi.so (cli/)
endif()

# Warnings for our own targets only.
add_library(impactkit_warnings INTERFACE)
target_compile_options(impactkit_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${IMPACTKIT_WARNINGS_AS_ERRORS}>:-Werror>)

# impactkit_add_library(name SOURCES ... DEPS ...): one library per module, public headers in
# <module>/include/impactkit/<module>/, exported as impactkit::<name>.
function(impactkit_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(impactkit_${name} ${ARG_SOURCES})
  add_library(impactkit::${name} ALIAS impactkit_${name})
  set_target_properties(impactkit_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME impactkit_${name})
  target_include_directories(impactkit_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(impactkit_${name} PUBLIC impactkit_version ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS}
    $<BUILD_INTERFACE:impactkit_warnings>)
  target_compile_features(impactkit_${name} PUBLIC cxx_std_20)
  if(IMPACTKIT_FUZZ AND name MATCHES "^(laws|core)$")  # what fuzz/ links
    target_compile_options(impactkit_${name} PRIVATE ${IMPACTKIT_FUZZ_COVERAGE})
  endif()
  install(TARGETS impactkit_${name} EXPORT impactkitTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/impactkit/version.hpp @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/impactkit/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/impactkit)
# impactkit/version.hpp for every module.
add_library(impactkit_version INTERFACE)
target_include_directories(impactkit_version INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(impactkit_version PROPERTIES EXPORT_NAME version)
install(TARGETS impactkit_version EXPORT impactkitTargets)

add_subdirectory(laws)
add_subdirectory(core)
add_subdirectory(analysis)
add_subdirectory(proofs_checks)
add_subdirectory(cli)

# The Python module (python/, docs/python.md): on by default when pybind11 (Debian's pybind11-dev
# CMake config), the Python 3 interpreter and headers and numpy are found. /usr/bin/python3 is
# preferred when the user names no interpreter: a pyenv python3 first on PATH may lack numpy.
# Off in sanitized trees (scripts/test): an uninstrumented interpreter cannot load an ASan module.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python 3 interpreter (module, tests)")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(impactkit_python_default ON)
else()
  set(impactkit_python_default OFF)
endif()
option(IMPACTKIT_PYTHON "Build the Python module impactkit (pybind11, numpy)" ${impactkit_python_default})
if(IMPACTKIT_PYTHON)
  if(NOT (Python3_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "IMPACTKIT_PYTHON=ON needs pybind11 (pybind11-dev), Python 3 with its headers "
                        "(python3-dev) and numpy (python3-numpy): scripts/setup installs them")
  endif()
  add_subdirectory(python)
else()
  message(STATUS "impactkit: the Python module is off (IMPACTKIT_PYTHON=OFF, or pybind11, the "
                 "Python 3 headers or numpy not found)")
endif()

if(IMPACTKIT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

if(IMPACTKIT_BUILD_TESTS)
  enable_testing()
  if(IMPACTKIT_FUZZ)
    add_subdirectory(fuzz)
  endif()
  find_package(Boost 1.74 REQUIRED COMPONENTS unit_test_framework)
  add_subdirectory(tests)
endif()

# Exported CMake package: find_package(impactkit) in a downstream project.
include(CMakePackageConfigHelpers)
install(EXPORT impactkitTargets NAMESPACE impactkit:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/impactkit)
configure_package_config_file(cmake/impactkitConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/impactkitConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/impactkit)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/impactkitConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/impactkitConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/impactkitConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/impactkit)
