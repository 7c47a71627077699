# proofs_checks/ holds two libraries, each linking only what it uses:
#   certification/  impactkit::certification  certification of impact laws: public API on laws
#                   (and Eigen) only; privately analysis' atomic_file and gnuplot (report and
#                   sweep files), Ipopt (robustness_margin), GLPK (region_interior).
#   checks/         impactkit::checks  one check per claim of the paper: public API on core;
#                   privately analysis (run_directory, atomic_file) and certification (check_suite).
# impactkit::proofs_checks (INTERFACE) links both, for users of the whole module (cli, benchmarks).
# Every <library>/src/*.cpp is part of its library; public headers stay
# impactkit/proofs_checks/<unit>.hpp in both.
add_subdirectory(certification)
add_subdirectory(checks)

add_library(impactkit_proofs_checks INTERFACE)
add_library(impactkit::proofs_checks ALIAS impactkit_proofs_checks)
set_target_properties(impactkit_proofs_checks PROPERTIES EXPORT_NAME proofs_checks)
target_link_libraries(impactkit_proofs_checks INTERFACE impactkit::certification impactkit::checks)
install(TARGETS impactkit_proofs_checks EXPORT impactkitTargets)
