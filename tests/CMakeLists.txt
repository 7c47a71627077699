# One Boost.Test module per unit; tests/ mirrors the module folders. Every file
# tests/<module>/test_<unit>.cpp is a Boost.Test module registered with ctest as <module>.<unit>.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
if(NOT IMPACTKIT_WITH_MPI)  # test_*_mpi.cpp run `mpirun ... impactkit`: only with MPI built in
  list(FILTER test_sources EXCLUDE REGEX "_mpi\\.cpp$")
endif()
# Each test links only the module it tests (and so, transitively, the modules below it): a test
# of laws cannot include core, a test of core cannot include analysis. The layering is
# laws <- core <- analysis <- proofs_checks <- cli; a module not listed here (cli) links all.
# proofs_checks is two libraries: a test of a claim check (the units listed in
# impactkit_check_units) links impactkit::checks, every other proofs_checks test links
# impactkit::certification (laws only), so a certification test cannot include core.
set(impactkit_test_libs_laws impactkit::laws)
set(impactkit_test_libs_core impactkit::core)
set(impactkit_test_libs_analysis impactkit::analysis)
set(impactkit_test_libs_proofs_checks impactkit::certification)
set(impactkit_check_units check_suite theorem1_ais corollary1_continuity proposition2_bounds
    energy_identity)
# The CLI's own units (the field-flag table, the error report) link the CLI minus main.cpp.
set(impactkit_cli_units field_flags)
# Tests whose own code does the heavy computing: built at the tree's optimisation (see below).
set(impactkit_tests_computing analysis.gated_observer)
set(impactkit_test_libs_all impactkit::proofs_checks impactkit::analysis impactkit::core
    impactkit::laws)
foreach(src IN LISTS test_sources)
  get_filename_component(unit ${src} NAME_WE)
  string(REGEX REPLACE "^test_" "" unit ${unit})
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(module ${dir} NAME)
  set(name ${module}.${unit})
  add_executable(test_${name} ${src})
  if(module STREQUAL "proofs_checks" AND unit IN_LIST impactkit_check_units)
    set(libs impactkit::checks)
  elseif(module STREQUAL "cli" AND unit IN_LIST impactkit_cli_units)
    set(libs impactkit_cli impactkit::proofs_checks)  # the test throws from the libraries too
  elseif(DEFINED impactkit_test_libs_${module})
    set(libs ${impactkit_test_libs_${module}})
  else()
    set(libs ${impactkit_test_libs_all})
  endif()
  target_link_libraries(test_${name} PRIVATE ${libs} Boost::unit_test_framework Boost::headers
    nlohmann_json::nlohmann_json fmt::fmt impactkit_warnings)
  # tests/support: helpers shared by every module's tests (random matrices, matrix comparison).
  target_include_directories(test_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
    ${CMAKE_CURRENT_SOURCE_DIR}/support ${PROJECT_BINARY_DIR}/generated)
  target_compile_definitions(test_${name} PRIVATE BOOST_TEST_DYN_LINK
    IMPACTKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IMPACTKIT_CLI="$<TARGET_FILE:impactkit>")
  # Tests that run the real executable (the CLI tests, and any test naming IMPACTKIT_CLI or
  # including the CLI runner) wait for it to be built.
  file(READ ${src} test_text)
  if(module STREQUAL "cli" OR test_text MATCHES "IMPACTKIT_CLI|cli_runner\\.hpp")
    add_dependencies(test_${name} impactkit)
  endif()
  # A test's own code is checks and set-up: in Release it is built at -O1 (10-20 % less compile
  # time), in the sanitized tree at -O0 (every sanitizer check kept, about half the compile time;
  # docs/benchmarks.md, "Build time"); the libraries it tests keep the tree's optimisation.
  # A test whose own code is its hot path keeps the tree's level (sanitized analysis.gated_observer:
  # 58.7 s at -O0 against 43.6 s at -O2, for 9 s more compile time).
  if(NOT name IN_LIST impactkit_tests_computing)
    target_compile_options(test_${name} PRIVATE ${IMPACTKIT_CHECK_CODE_OPT})
  endif()
  add_test(NAME ${name} COMMAND test_${name} --report_level=short)
  set_tests_properties(${name} PROPERTIES LABELS ${module})
endforeach()
if(IMPACTKIT_WITH_MPI AND TARGET test_cli.montecarlo_mpi)
  target_compile_definitions(test_cli.montecarlo_mpi PRIVATE IMPACTKIT_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
# cli.mpi_plugin runs in both trees; with MPI it also runs mpirun and needs the plugin built.
if(IMPACTKIT_WITH_MPI AND TARGET test_cli.mpi_plugin)
  target_compile_definitions(test_cli.mpi_plugin PRIVATE IMPACTKIT_TEST_WITH_MPI=1
    IMPACTKIT_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

# A downstream project built against the installed tree: find_package(impactkit) must work.
# (Not in sanitized trees: the downstream program is built without the sanitizer runtime.)
if(NOT IMPACTKIT_SANITIZE)
# With the Python module, the installed package is imported from outside the tree too.
set(impactkit_package_python "")
if(IMPACTKIT_PYTHON)
  set(impactkit_package_python -DPYTHON=${Python3_EXECUTABLE}
      -DPYTHON_INSTALL_DIR=${IMPACTKIT_PYTHON_INSTALL_DIR})
endif()
add_test(NAME package.downstream
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package ${impactkit_package_python}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run.cmake)
set_tests_properties(package.downstream PROPERTIES LABELS package)
endif()

# Scripts and docs run end to end against this tree's CLI (tests/scripts/). Not in sanitized trees:
# they exercise no code the C++ tests do not, and the sanitizers would multiply their minutes.
if(NOT IMPACTKIT_SANITIZE)
foreach(unit reproduce_paper tutorial)
  add_test(NAME scripts.${unit} COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_${unit}.py
           $<TARGET_FILE:impactkit> ${PROJECT_SOURCE_DIR})
  set_tests_properties(scripts.${unit} PROPERTIES LABELS scripts TIMEOUT 600)
endforeach()
endif()

# The Python module's tests (tests/python/test_*.py, pytest through /usr/bin/python3 or the
# interpreter CMake found), one ctest entry python.<file> per file (found by a glob: a new file
# needs no change here), with the build's package on PYTHONPATH and the CLI to compare with.
# Not in sanitized trees (IMPACTKIT_PYTHON=OFF there): an uninstrumented interpreter cannot load
# an ASan module. A file without tests yet (pytest's exit code 5) is reported as skipped.
if(IMPACTKIT_PYTHON)
  file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(py IN LISTS python_tests)
    get_filename_component(unit ${py} NAME_WE)
    string(REGEX REPLACE "^test_" "" unit ${unit})
    add_test(NAME python.${unit}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${py}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python.${unit} PROPERTIES LABELS python TIMEOUT 600 SKIP_RETURN_CODE 5
      ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python;IMPACTKIT_CLI=$<TARGET_FILE:impactkit>;IMPACTKIT_SOURCE_DIR=${PROJECT_SOURCE_DIR};IMPACTKIT_BUILD_DIR=${PROJECT_BINARY_DIR};MPLBACKEND=Agg")
  endforeach()
endif()
