# The impactkit executable: main.cpp over impactkit_cli, a static library of every other
# cli/*.cpp (one file per subcommand plus shared plumbing), which the tests of the CLI's own
# units (tests/cli/test_field_flags.cpp) link as well. Not installed, not part of the API.
# Under mpirun, the MPI calls run in the plugin impactkit-mpi.so (cli/mpi_plugin/*.cpp,
# mpi_plugin.hpp): the executable links no MPI library even with IMPACTKIT_WITH_MPI=ON.
# certify and check run in the plugin impactkit-certify.so (cli/plugin/*.cpp, proofs_plugin.hpp),
# next to the executable: the executable itself does not link Ipopt, GLPK or LAPACK, so that a
# simulate or observe process maps only the libraries it uses (docs/benchmarks.md, "Start-up").
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(impactkit_cli STATIC ${sources})
target_include_directories(impactkit_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(impactkit_cli PUBLIC impactkit::analysis impactkit::core
  impactkit::laws CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt ${CMAKE_DL_LIBS}
  PRIVATE impactkit_warnings)
target_compile_options(impactkit_cli PRIVATE ${IMPACTKIT_CLI_CODE_OPT})  # -O0 when sanitized
# The options of certify and check hold CheckSuiteOptions (plain data): headers only.
target_include_directories(impactkit_cli PUBLIC
  $<TARGET_PROPERTY:impactkit_checks,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:impactkit_certification,INTERFACE_INCLUDE_DIRECTORIES>)
if(IMPACTKIT_WITH_MPI)  # study_mpi.cpp opens impactkit-mpi.so under mpirun (below)
  target_compile_definitions(impactkit_cli PRIVATE IMPACTKIT_WITH_MPI=1)
endif()
add_executable(impactkit ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(impactkit PRIVATE impactkit_cli impactkit_warnings)
target_compile_options(impactkit PRIVATE ${IMPACTKIT_CLI_CODE_OPT})
# The plugin resolves the executable's cli_support symbols (BadInput, setPhase, Progress, ...):
# one copy of the CLI's state. --as-needed: no DT_NEEDED entry for a library nothing calls.
set_target_properties(impactkit PROPERTIES ENABLE_EXPORTS ON)
target_link_options(impactkit PRIVATE -Wl,--as-needed)
install(TARGETS impactkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

file(GLOB plugin_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/plugin/*.cpp)
add_library(impactkit_certify_plugin MODULE ${plugin_sources})
set_target_properties(impactkit_certify_plugin PROPERTIES PREFIX "" OUTPUT_NAME impactkit-certify
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(impactkit_certify_plugin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(impactkit_certify_plugin PRIVATE impactkit::proofs_checks impactkit::analysis
  impactkit::core impactkit::laws CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
  impactkit_warnings)
target_compile_options(impactkit_certify_plugin PRIVATE ${IMPACTKIT_CLI_CODE_OPT})
add_dependencies(impactkit impactkit_certify_plugin)
# Next to the executable, where proofsPluginSymbol looks (the directory of /proc/self/exe); its
# RUNPATH $ORIGIN/../lib finds the toolkit's libraries as the executable's does.
install(TARGETS impactkit_certify_plugin LIBRARY DESTINATION ${CMAKE_INSTALL_BINDIR})

# The MPI plugin (IMPACTKIT_WITH_MPI): the only target that links OpenMPI. Opened by
# study_mpi.cpp from the executable's directory only in a process an MPI launcher started.
if(IMPACTKIT_WITH_MPI)
  file(GLOB mpi_plugin_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi_plugin/*.cpp)
  add_library(impactkit_mpi_plugin MODULE ${mpi_plugin_sources})
  set_target_properties(impactkit_mpi_plugin PROPERTIES PREFIX "" OUTPUT_NAME impactkit-mpi
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  target_include_directories(impactkit_mpi_plugin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(impactkit_mpi_plugin PRIVATE MPI::MPI_CXX impactkit::analysis
    impactkit_warnings)
  target_link_options(impactkit_mpi_plugin PRIVATE -Wl,--as-needed)
  add_dependencies(impactkit impactkit_mpi_plugin)
  install(TARGETS impactkit_mpi_plugin LIBRARY DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
