# Every proofs_checks/checks/src/*.cpp is part of impactkit::checks.
# Public: core (the headers take LinearLagrangianSystem, EventLog, IntegratorOptions).
# Private: analysis (check_suite's run directory and atomic files) and certification
# (check_suite certifies the system's impact law).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
impactkit_add_library(checks SOURCES ${sources}
  PUBLIC_DEPS impactkit::core
  PRIVATE_DEPS impactkit::analysis impactkit::certification nlohmann_json::nlohmann_json fmt::fmt)
