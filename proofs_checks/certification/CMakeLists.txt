# Every proofs_checks/certification/src/*.cpp is part of impactkit::certification.
# Public: laws only. Private: analysis for atomic_file and gnuplot (certification_report,
# restitution_sweep; analysis::GnuplotError and core::IoError can leave those two writers).
# GLPK (Debian libglpk-dev): the small LPs deciding full-dimensionality of linear pieces.
find_path(GLPK_INCLUDE_DIR glpk.h)
find_library(GLPK_LIBRARY glpk)
if(NOT GLPK_INCLUDE_DIR OR NOT GLPK_LIBRARY)
  message(FATAL_ERROR "GLPK not found (glpk.h / libglpk): install it with apt-get install -y libglpk-dev")
endif()
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
impactkit_add_library(certification SOURCES ${sources}
  PUBLIC_DEPS impactkit::laws
  PRIVATE_DEPS impactkit::analysis PkgConfig::IPOPT nlohmann_json::nlohmann_json fmt::fmt
               ${GLPK_LIBRARY})
target_include_directories(impactkit_certification PRIVATE ${GLPK_INCLUDE_DIR})
