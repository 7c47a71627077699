# Every proofs_checks/src/*.cpp is part of impactkit::proofs_checks.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
impactkit_add_library(proofs_checks SOURCES ${sources}
  PUBLIC_DEPS impactkit::analysis impactkit::core impactkit::laws
  PRIVATE_DEPS PkgConfig::IPOPT nlohmann_json::nlohmann_json fmt::fmt)
