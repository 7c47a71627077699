# The impactkit executable: main.cpp over impactkit_cli, a static library of every other
# cli/*.cpp (one file per subcommand plus shared plumbing), which the tests of the CLI's own
# units (tests/cli/test_field_flags.cpp) link as well. Not installed, not part of the API.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(impactkit_cli STATIC ${sources})
target_include_directories(impactkit_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(impactkit_cli PUBLIC impactkit::proofs_checks impactkit::analysis impactkit::core
  impactkit::laws CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt PRIVATE impactkit_warnings)
if(IMPACTKIT_WITH_MPI)  # montecarlo_mpi.cpp: `mpirun -n R impactkit montecarlo ...`
  target_link_libraries(impactkit_cli PUBLIC MPI::MPI_CXX)
  target_compile_definitions(impactkit_cli PRIVATE IMPACTKIT_WITH_MPI=1)
endif()
add_executable(impactkit ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(impactkit PRIVATE impactkit_cli impactkit_warnings)
install(TARGETS impactkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
