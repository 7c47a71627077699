# Installs the build tree into a scratch prefix, then configures, builds and runs a tiny
# downstream project that uses find_package(impactkit); with PYTHON (the module is built), imports
# the installed Python package from outside the trees and runs one impact and a short observe.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "install failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/package/downstream -B ${WORK_DIR}/build
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "downstream configure failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "downstream build failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/downstream RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "downstream program failed (${rc}): ${out}")
endif()
message(STATUS "downstream: ${out}")

if(PYTHON)
  # From the work directory (outside the source and build trees), with only the installed
  # package on the path: the module must find the installed libraries through its RUNPATH.
  set(code "import impactkit, numpy as np; s = impactkit.System.example('double-mass'); \
r = impactkit.impact(s, [-1.0, 0.5], closed=[0]); assert abs(r.gamma_plus[0] - 0.8) < 1e-12; \
o = impactkit.observe(s, t_end=2.0); assert o.V[-1] <= o.V[0]; \
assert impactkit.__file__.startswith('${WORK_DIR}/prefix'), impactkit.__file__; \
print('python', impactkit.__version__, r.gamma_plus, o.summary['V_end'])")
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=PYTHONHOME
                          PYTHONPATH=${WORK_DIR}/prefix/${PYTHON_INSTALL_DIR} ${PYTHON} -c "${code}"
                  WORKING_DIRECTORY ${WORK_DIR} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "the installed Python package failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "installed python package: ${out}")
endif()
