# Installs the already-built project into a scratch prefix, then configures,
# builds and runs package/ against it with find_package(dnfkit).
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${WORK_DIR}/build
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the consumer failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the consumer failed (${rc})")
endif()
foreach(program consumer io_only_consumer)
  execute_process(COMMAND ${WORK_DIR}/build/${program} RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "the ${program} program failed (${rc})")
  endif()
endforeach()

# The Python package, where it was built: importable from the prefix's
# lib/python3/dist-packages (Debian's python3 path) with PYTHONPATH.
set(_python_dir ${WORK_DIR}/prefix/lib/python3/dist-packages)
if(PYTHON)
  if(NOT EXISTS ${_python_dir}/dnfkit/__init__.py)
    message(FATAL_ERROR "the bindings were built, but cmake --install put no package in ${_python_dir}")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${_python_dir} ${PYTHON} -c
                          "import dnfkit, dnfkit.mne; assert dnfkit.__file__.startswith('${_python_dir}'); print(dnfkit.__version__)"
                  RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "the installed Python package does not import (${rc})")
  endif()
endif()
