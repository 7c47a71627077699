# The Python module impactkit (docs/python.md): _impactkit, a pybind11 extension over the
# libraries (no CLI subprocess), and the pure-Python package python/impactkit/ around it. The
# build tree's package is ${PROJECT_BINARY_DIR}/python/impactkit (PYTHONPATH=build/python); the
# install puts it into <prefix>/${IMPACTKIT_PYTHON_INSTALL_DIR}.
# Its sources are few on purpose (CI budget, docs/benchmarks.md): every Eigen-heavy conversion is
# in system.cpp and runs.cpp; module.cpp, errors.cpp and interruptible.cpp include no Eigen.
# cli/field_flags.cpp is compiled in too: the one table of field paths to option names.
set(impactkit_python_dir ${PROJECT_BINARY_DIR}/python/impactkit)
pybind11_add_module(_impactkit MODULE
  src/module.cpp src/errors.cpp src/system.cpp src/runs.cpp src/studies.cpp src/studies_proofs.cpp src/studies_sweeps.cpp
  src/studies_continuation.cpp
  src/interruptible.cpp src/json_to_python.cpp ${PROJECT_SOURCE_DIR}/cli/field_flags.cpp)
target_include_directories(_impactkit PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
  ${PROJECT_SOURCE_DIR}/cli ${Python3_NumPy_INCLUDE_DIRS})
target_link_libraries(_impactkit PRIVATE impactkit::proofs_checks impactkit::analysis impactkit::core impactkit::laws
  nlohmann_json::nlohmann_json fmt::fmt impactkit_warnings)
set_target_properties(_impactkit PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${impactkit_python_dir})
# pybind11 links with g++'s -flto: let the link-time code generation use the jobserver/cores
# instead of the serial fallback (and its warning).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_link_options(_impactkit PRIVATE -flto=auto)
endif()
# The pure-Python part next to the extension, so that the build tree is an importable package.
foreach(file __init__.py __init__.pyi py.typed)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/impactkit/${file} ${impactkit_python_dir}/${file}
                 COPYONLY)
endforeach()

# Installed into <prefix>/lib/python3.X/site-packages/impactkit (PYTHONPATH=<prefix>/lib/
# python3.X/site-packages); the RUNPATH finds the toolkit's libraries in <prefix>/${CMAKE_INSTALL_LIBDIR}.
set(IMPACTKIT_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
    CACHE STRING "Where the impactkit Python package is installed, relative to the prefix")
file(RELATIVE_PATH impactkit_python_rpath "/prefix/${IMPACTKIT_PYTHON_INSTALL_DIR}/impactkit"
     "/prefix/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(_impactkit PROPERTIES INSTALL_RPATH "$ORIGIN/${impactkit_python_rpath}")
install(TARGETS _impactkit LIBRARY DESTINATION ${IMPACTKIT_PYTHON_INSTALL_DIR}/impactkit)
install(FILES impactkit/__init__.py impactkit/__init__.pyi impactkit/py.typed
        DESTINATION ${IMPACTKIT_PYTHON_INSTALL_DIR}/impactkit)
