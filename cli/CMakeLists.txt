# The impactkit executable: every cli/*.cpp (one file per subcommand plus shared plumbing).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(impactkit ${sources})
target_include_directories(impactkit PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(impactkit PRIVATE impactkit::proofs_checks impactkit::analysis impactkit::core
  impactkit::laws CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt impactkit_warnings)
if(IMPACTKIT_WITH_MPI)  # montecarlo_mpi.cpp: `mpirun -n R impactkit montecarlo ...`
  target_link_libraries(impactkit PRIVATE MPI::MPI_CXX)
  target_compile_definitions(impactkit PRIVATE IMPACTKIT_WITH_MPI=1)
endif()
install(TARGETS impactkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
