# Every analysis/src/*.cpp is part of impactkit::analysis.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
impactkit_add_library(analysis SOURCES ${sources}
  PUBLIC_DEPS impactkit::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json fmt::fmt)
