# impactkit::core, grouped by what each unit is (the same folders in src/ and in the public
# include tree impactkit/core/):
#   model/        the system: SystemDescription, its validation, LinearLagrangianSystem, f(t), the
#                 persistent-contact forces
#   io/           system files, event logs, the I/O error type
#   examples/     the paper's examples (double mass, cantilever beam modes)
#   integrators/  smooth phases: CVODE, the exact piecewise-LTI flow, the fixed-step time steppers
#   engine/       the event-driven engine: event resolution, accumulations, the output schedule,
#                 master / observer / slave runs
#   tangent/      tangent dynamics: saltation matrices, the fundamental matrix, the propagator
# Headers private to core live beside their sources and are included as "<group>/<name>.hpp".
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*/*.cpp)
impactkit_add_library(core SOURCES ${sources}
  PUBLIC_DEPS impactkit::laws Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp fmt::fmt Boost::headers SUNDIALS::cvode)
target_include_directories(impactkit_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
