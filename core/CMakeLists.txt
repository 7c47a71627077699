# Every core/src/*.cpp is part of impactkit::core.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
impactkit_add_library(core SOURCES ${sources}
  PUBLIC_DEPS impactkit::laws Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp fmt::fmt Boost::headers SUNDIALS::cvode)
