# The documentation's checks (issue 28): tests/docs/check_docs.py,
# run_examples.py and run_doc_examples.py, with Debian's python3 (the figures
# need matplotlib and the Python package of this build, docs/python.md's
# blocks numpy and MNE; the rest the standard library only).
find_program(DNFKIT_DOCS_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DNFKIT_DOCS_PYTHON)
  message(STATUS "/usr/bin/python3 not found: the documentation's tests are not registered")
  return()
endif()
set(_check ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.py)
set(_programs --dnfkit $<TARGET_FILE:dnfkit> --dnfkitd $<TARGET_FILE:dnfkitd> --emulator $<TARGET_FILE:attys-emulator>)

# Every flag of dnfkit/dnfkitd/attys-emulator and every TOML key (--list-keys)
# documented, every documented flag real, every relative link and anchor resolving.
add_test(NAME docs_drift COMMAND ${DNFKIT_DOCS_PYTHON} ${_check} drift --root ${PROJECT_SOURCE_DIR} ${_programs})
# The checker fails when a flag or a key is added undocumented, a flag that does
# not exist is documented, or a link breaks.
add_test(NAME docs_drift_selftest COMMAND ${DNFKIT_DOCS_PYTHON} ${_check} selftest --root ${PROJECT_SOURCE_DIR} ${_programs})

if(NOT DNFKIT_SANITIZE)
  # docs/make_figures.py regenerates every image into this build folder from
  # ../shared/datasets (skipped, with the reason, without it); every linked
  # image must exist in the repository and, where the script makes it, anew.
  add_test(NAME docs_figures
           COMMAND ${DNFKIT_DOCS_PYTHON} ${_check} figures --root ${PROJECT_SOURCE_DIR} --dnfkit $<TARGET_FILE:dnfkit>
                   --python-dir ${PROJECT_BINARY_DIR}/python --datasets ${DNFKIT_SHARED_DATASETS}
                   --out ${CMAKE_CURRENT_BINARY_DIR}/images)
  set_tests_properties(docs_figures PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 ENVIRONMENT "MPLBACKEND=Agg")
  # README.md's four examples, each in an empty folder with this build.
  add_test(NAME docs_readme_examples
           COMMAND ${DNFKIT_DOCS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_examples.py --root ${PROJECT_SOURCE_DIR}
                   ${_programs} --python-dir ${PROJECT_BINARY_DIR}/python)
  set_tests_properties(docs_readme_examples PROPERTIES TIMEOUT 400)
  # Every ```sh and ```python block of docs/*.md (issue 35), each in an empty
  # folder with this build, its inputs made first, sudo/systemctl (and GNU
  # parallel where it is absent) as stand-ins that record their calls. About 50 s.
  add_test(NAME docs_examples
           COMMAND ${DNFKIT_DOCS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_doc_examples.py --root ${PROJECT_SOURCE_DIR}
                   ${_programs} --python-dir ${PROJECT_BINARY_DIR}/python)
  set_tests_properties(docs_examples PROPERTIES TIMEOUT 300)
endif()
