# The Python package `dnfkit`: the extension module _dnfkit (pybind11) and
# the pure-Python parts (dnfkit/), assembled in ${CMAKE_BINARY_DIR}/python so
# that `PYTHONPATH=build/python python3 -c "import dnfkit"` works from the
# build tree; installed under ${prefix}/lib/python3/dist-packages (Debian's
# python3 path).
#
# On by default when pybind11 and Debian's python3 with numpy (interpreter,
# headers, NumPy) are found. Never with the sanitizers or the fuzz build:
# an extension built with ASan cannot be loaded by a plain python3.

if(DNFKIT_SANITIZE OR DNFKIT_FUZZ)
  message(STATUS "Python bindings: not built with DNFKIT_SANITIZE/DNFKIT_FUZZ "
                 "(an ASan extension module cannot be loaded by plain python3)")
  return()
endif()

# Debian's interpreter, whose numpy and MNE the bindings are for (a python3
# earlier on PATH, pyenv's say, may lack them); another one with
# -DPython3_EXECUTABLE=...
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy QUIET)
find_package(pybind11 2.6 CONFIG QUIET)

set(_dnfkit_python_found OFF)
if(Python3_FOUND AND Python3_NumPy_FOUND AND pybind11_FOUND)
  set(_dnfkit_python_found ON)
endif()
option(DNFKIT_BUILD_PYTHON "Build the Python bindings (python/; needs pybind11 and python3 with numpy)"
       ${_dnfkit_python_found})

if(NOT DNFKIT_BUILD_PYTHON)
  if(_dnfkit_python_found)
    message(STATUS "Python bindings: off (DNFKIT_BUILD_PYTHON=OFF)")
  else()
    message(STATUS "Python bindings: off (not found: pybind11 ${pybind11_FOUND}, python3 ${Python3_EXECUTABLE} "
                   "with headers ${Python3_Development.Module_FOUND} and numpy ${Python3_NumPy_FOUND}; "
                   ".ci/install-deps.sh installs pybind11-dev, python3-dev and python3-numpy)")
  endif()
  return()
endif()
if(NOT _dnfkit_python_found)
  message(FATAL_ERROR "DNFKIT_BUILD_PYTHON=ON needs pybind11 (pybind11-dev) and python3 with its headers and numpy "
                      "(python3-dev, python3-numpy): run .ci/install-deps.sh")
endif()
message(STATUS "Python bindings: on (${Python3_EXECUTABLE} ${Python3_VERSION}, numpy ${Python3_NumPy_VERSION}, "
               "pybind11 ${pybind11_VERSION})")
# For the tests (tests/CMakeLists.txt) and the README's commands.
set(DNFKIT_PYTHON_INTERPRETER ${Python3_EXECUTABLE} CACHE FILEPATH "The python3 the bindings are built for" FORCE)

set(DNFKIT_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/dnfkit)
# NO_EXTRAS: no LTO (its serial link is slow here, and GCC 12 reports a
# -Wstringop-overflow false positive in libstdc++ at link time).
pybind11_add_module(dnfkit_python MODULE NO_EXTRAS src/module.cpp src/dsp.cpp src/chain.cpp)
set_target_properties(dnfkit_python PROPERTIES
  OUTPUT_NAME _dnfkit
  LIBRARY_OUTPUT_DIRECTORY ${DNFKIT_PYTHON_PACKAGE_DIR}
  CXX_VISIBILITY_PRESET hidden)
# pybind11's and Python's headers are not ours: they come through imported
# targets, whose include folders are SYSTEM, so the project's warnings
# (errors here) apply to the bindings' own code only.
target_compile_definitions(dnfkit_python PRIVATE DNFKIT_VERSION="${PROJECT_VERSION}")
target_link_libraries(dnfkit_python PRIVATE dnfkit::pipeline dnfkit::datasets dnfkit_build_flags)

# The pure-Python files, copied beside the module at build time.
set(_dnfkit_python_sources __init__.py __init__.pyi bids.py mne.py py.typed)
set(_dnfkit_python_copies)
foreach(f ${_dnfkit_python_sources})
  add_custom_command(OUTPUT ${DNFKIT_PYTHON_PACKAGE_DIR}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/dnfkit/${f} ${DNFKIT_PYTHON_PACKAGE_DIR}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dnfkit/${f}
                     COMMENT "python/dnfkit/${f}")
  list(APPEND _dnfkit_python_copies ${DNFKIT_PYTHON_PACKAGE_DIR}/${f})
endforeach()
add_custom_target(dnfkit_python_files ALL DEPENDS ${_dnfkit_python_copies})
add_dependencies(dnfkit_python dnfkit_python_files)

set(DNFKIT_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the package dnfkit, relative to the prefix (Debian's python3 path)")
install(TARGETS dnfkit_python LIBRARY DESTINATION ${DNFKIT_PYTHON_INSTALL_DIR}/dnfkit)
install(FILES ${_dnfkit_python_copies} DESTINATION ${DNFKIT_PYTHON_INSTALL_DIR}/dnfkit)
