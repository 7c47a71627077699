# Every laws/src/*.cpp is part of impactkit::laws.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
impactkit_add_library(laws SOURCES ${sources} PUBLIC_DEPS Eigen3::Eigen)
