find_package(GTest REQUIRED)
find_package(nlohmann_json REQUIRED)
include(GoogleTest)

set(DNFKIT_REFERENCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/reference)
# Real recordings live beside the project, never inside it.
get_filename_component(DNFKIT_SHARED_DATASETS ${PROJECT_SOURCE_DIR}/../shared/datasets ABSOLUTE)

# dnfkit_test(NAME SOURCES... LINK ...): a GoogleTest program registered test by test.
function(dnfkit_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} support/reference.cpp)
  # The support code reads recordings with io::read_table and designs
  # filters with dsp (support/reference.hpp).
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    DNFKIT_REFERENCE_DIR="${DNFKIT_REFERENCE_DIR}"
    DNFKIT_SHARED_DATASETS="${DNFKIT_SHARED_DATASETS}")
  target_link_libraries(${name} PRIVATE ${ARG_LINK} dnfkit::io dnfkit::dsp GTest::gtest_main nlohmann_json::nlohmann_json dnfkit_build_flags)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

dnfkit_test(dnfkit_dsp_tests
  SOURCES dsp/test_biquad.cpp dsp/test_butterworth.cpp dsp/test_delay_line.cpp dsp/test_epochs.cpp
          dsp/test_fir.cpp dsp/test_lms.cpp dsp/test_stamp_clock.cpp dsp/test_stats.cpp dsp/test_trigger_onsets.cpp dsp/test_welch.cpp
          dsp/test_zero_phase.cpp
  LINK dnfkit::dsp)
dnfkit_test(dnfkit_dnf_tests SOURCES dnf/test_network.cpp dnf/test_dnf.cpp dnf/test_signal_preservation.cpp dnf/test_gaps.cpp dnf/test_running_state.cpp dnf/test_cancellers.cpp dnf/test_kernels.cpp LINK dnfkit::dnf dnfkit::datasets)
# (Not under the sanitizers: they add a module constructor to every object.)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_NM AND CMAKE_OBJDUMP AND NOT DNFKIT_SANITIZE)
  add_test(NAME dnf_kernel_objects_run_nothing_before_dispatch
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DOBJDUMP=${CMAKE_OBJDUMP} -Dchecked=0
                   "-DOBJECTS=$<TARGET_OBJECTS:dnfkit_dnf>" -P ${CMAKE_CURRENT_SOURCE_DIR}/dnf/kernel_objects.cmake)
endif()
dnfkit_test(dnfkit_no_allocation_tests SOURCES dnf/test_no_allocation.cpp LINK dnfkit::dnf dnfkit::closed_loop)
dnfkit_test(dnfkit_datasets_tests SOURCES datasets/test_datasets.cpp datasets/test_line_world.cpp
  LINK dnfkit::datasets dnfkit::closed_loop)
dnfkit_test(dnfkit_closed_loop_tests SOURCES closed_loop/test_controller.cpp closed_loop/test_learning_rules.cpp
          closed_loop/test_fcl_reference.cpp
  LINK dnfkit::closed_loop dnfkit::datasets)
dnfkit_test(dnfkit_io_tests SOURCES io/test_atomic_file.cpp io/test_attys.cpp io/test_attys_link.cpp io/test_live_recorder.cpp io/test_table.cpp
  LINK dnfkit::io)
# Lab Streaming Layer: the parsers and the XML, then dnfkit's outlet and
# inlet against each other on loopback (ports of their own, 26571..).
dnfkit_test(dnfkit_lsl_tests SOURCES lsl/test_protocol.cpp lsl/test_loopback.cpp LINK dnfkit::lsl_private)
dnfkit_test(dnfkit_lsl_no_allocation_tests SOURCES lsl/test_no_allocation.cpp LINK dnfkit::lsl_private)
dnfkit_test(dnfkit_pipeline_tests SOURCES pipeline/test_pipeline.cpp LINK dnfkit::pipeline dnfkit::datasets)
if(DNFKIT_BUILD_TOOLS)
  dnfkit_test(dnfkit_daemon_tests SOURCES daemon/test_daemon_parts.cpp daemon/test_lsl_sink.cpp daemon/test_pipeline.cpp daemon/test_sources.cpp
    daemon/test_view_model.cpp LINK dnfkit_daemon dnfkit::lsl_private)
  # A sink added through the table alone: its file and the table with its
  # line, linked before the daemon's library (whose own table is then not).
  dnfkit_test(dnfkit_example_sink_tests SOURCES daemon/example_sink/test_example_sink.cpp
    daemon/example_sink/counting_sink.cpp daemon/example_sink/sink_types.cpp LINK dnfkit_daemon)
endif()

# Lab Streaming Layer against the real liblsl (issue 25): tests/lsl/interop.py
# builds liblsl from ../shared/vendor into lsl-ref/ of this build folder once
# (the fixture lsl_liblsl_build, about 2 minutes), then the partner programs
# linking it (tests/lsl/partner/, never one of dnfkit's targets), and runs
# each scenario between them and dnfkit's peer, in a network namespace of
# its own where it can. Without ../shared/vendor every one says why and is
# skipped.
get_filename_component(DNFKIT_SHARED_VENDOR ${PROJECT_SOURCE_DIR}/../shared/vendor ABSOLUTE)
add_executable(dnfkit_lsl_peer lsl/peer.cpp)
target_link_libraries(dnfkit_lsl_peer PRIVATE dnfkit::lsl_private Threads::Threads dnfkit_build_flags)
find_program(DNFKIT_LSL_PYTHON NAMES python3)
if(DNFKIT_LSL_PYTHON)
  # Each scenario runs in a network namespace of its own when this works (root).
  execute_process(COMMAND unshare -n -- true RESULT_VARIABLE _dnfkit_lsl_unshare OUTPUT_QUIET ERROR_QUIET)
  set(_dnfkit_lsl_netns FALSE)
  if(_dnfkit_lsl_unshare EQUAL 0)
    set(_dnfkit_lsl_netns TRUE)
  endif()
  set(_dnfkit_lsl_args --vendor ${DNFKIT_SHARED_VENDOR} --cache ${PROJECT_BINARY_DIR}/lsl-ref
                       --partner-source ${CMAKE_CURRENT_SOURCE_DIR}/lsl/partner)
  add_test(NAME lsl_liblsl_build COMMAND ${DNFKIT_LSL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/lsl/interop.py build ${_dnfkit_lsl_args})
  set_tests_properties(lsl_liblsl_build PROPERTIES SKIP_RETURN_CODE 77 FIXTURES_SETUP liblsl TIMEOUT 1200)
  if(DNFKIT_BUILD_TOOLS)
    list(APPEND _dnfkit_lsl_args --tool $<TARGET_FILE:dnfkit>)  # `dnfkit lsl list` in list_streams
  endif()
  foreach(scenario outlet_to_liblsl outlet_float32 liblsl_to_inlet inlet_recovers liblsl_recovers slow_inlet idle_feeds list_streams
                   markers_one_process lan_multicast)
    add_test(NAME lsl_interop_${scenario}
             COMMAND ${DNFKIT_LSL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/lsl/interop.py run ${scenario} ${_dnfkit_lsl_args}
                     --peer $<TARGET_FILE:dnfkit_lsl_peer>)
    set_tests_properties(lsl_interop_${scenario} PROPERTIES SKIP_RETURN_CODE 77 FIXTURES_REQUIRED liblsl TIMEOUT 300)
    if(NOT _dnfkit_lsl_netns)
      # On the host's loopback the scenarios would see each other's streams: one at a time.
      set_tests_properties(lsl_interop_${scenario} PROPERTIES RESOURCE_LOCK lsl_host_loopback)
    endif()
  endforeach()
  if(DNFKIT_BUILD_TOOLS)
    # dnfkitd's [lsl] outlets read by liblsl beside a TCP client of the same daemon.
    # and a liblsl outlet feeding dnfkitd's [source] type = "lsl"; the outlets of a daemon on
    # a lossy (emulated) Attys link; a restarted daemon recovered by a liblsl inlet, and a
    # restarted amplifier by the daemon.
    foreach(scenario daemon_outlet daemon_inlet daemon_inlet_recovers daemon_gaps daemon_restart)
      add_test(NAME lsl_interop_${scenario}
               COMMAND ${DNFKIT_LSL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/lsl/interop.py run ${scenario} ${_dnfkit_lsl_args}
                       --peer $<TARGET_FILE:dnfkit_lsl_peer> --daemon $<TARGET_FILE:dnfkitd>
                       --emulator $<TARGET_FILE:attys-emulator>)
      set_tests_properties(lsl_interop_${scenario} PROPERTIES SKIP_RETURN_CODE 77 FIXTURES_REQUIRED liblsl TIMEOUT 300)
      if(NOT _dnfkit_lsl_netns)
        set_tests_properties(lsl_interop_${scenario} PROPERTIES RESOURCE_LOCK lsl_host_loopback)
      endif()
    endforeach()
  endif()
  # What "loopback only" means, with dnfkit's sockets alone (no liblsl, no ../shared).
  add_test(NAME lsl_loopback_only
           COMMAND ${DNFKIT_LSL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/lsl/interop.py run loopback_only ${_dnfkit_lsl_args}
                   --peer $<TARGET_FILE:dnfkit_lsl_peer>)
  set_tests_properties(lsl_loopback_only PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  if(DNFKIT_BUILD_TOOLS)
    # Issue 37: --check and the start agree on every declared shape (dnfkit's programs alone).
    add_test(NAME lsl_declared_shapes
             COMMAND ${DNFKIT_LSL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/lsl/interop.py run declared_shapes ${_dnfkit_lsl_args}
                     --peer $<TARGET_FILE:dnfkit_lsl_peer> --daemon $<TARGET_FILE:dnfkitd>)
    set_tests_properties(lsl_declared_shapes PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180)
    if(NOT _dnfkit_lsl_netns)
      set_tests_properties(lsl_declared_shapes PROPERTIES RESOURCE_LOCK lsl_host_loopback)
    endif()
  endif()
else()
  message(STATUS "python3 not found: the liblsl interoperability tests are not registered")
endif()

# Debian's python3 with scipy, numpy and MNE: the golden-vector generator
# and the checks against scipy/MNE below (dnfkit_clean_cli among them, so
# found before any test names it).
find_program(DNFKIT_REFERENCE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(DNFKIT_REFERENCE_PYTHON)
  execute_process(COMMAND ${DNFKIT_REFERENCE_PYTHON} -c "import scipy, numpy, mne"
                  RESULT_VARIABLE _dnfkit_reference_missing OUTPUT_QUIET ERROR_QUIET)
endif()

if(DNFKIT_BUILD_TOOLS)
  # The last argument makes a missing MNE a failure, not a skip.
  add_test(NAME dnfkit_clean_cli
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/clean_cli.sh $<TARGET_FILE:dnfkit>
                   ${DNFKIT_SHARED_DATASETS} "${DNFKIT_REFERENCE_PYTHON}" $<BOOL:${DNFKIT_REQUIRE_REFERENCE_TOOLS}>)
  # A BIDS study in, a derivatives dataset out (MNE reads both, bids-validator checks the raw paths).
  if(DNFKIT_REFERENCE_PYTHON)
    add_test(NAME dnfkit_bids_cli COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/bids_cli.py
                                          $<TARGET_FILE:dnfkit>)
  endif()
  add_test(NAME dnfkit_pipeline_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/pipeline_cli.sh $<TARGET_FILE:dnfkit>)
  add_test(NAME dnfkit_channels_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/channels_cli.sh $<TARGET_FILE:dnfkit>)
  # Issue 35's first hour: errors as messages with exit 1 or 2, --version, -O, --mains, --fs, binary files,
# NaN samples of a real recording bridged (skipped without ../shared/datasets).
  add_test(NAME dnfkit_first_hour_cli
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/first_hour_cli.sh $<TARGET_FILE:dnfkit> ${PROJECT_VERSION}
                   ${DNFKIT_SHARED_DATASETS})
  # Python's standard library only: the report check needs no scipy.
  find_program(DNFKIT_PYTHON NAMES python3 REQUIRED)
  # Every `dnfkit clean` option with 0, -1, 1e300, "" and "abc": exit 0, 1 or 2 with a message.
  add_test(NAME dnfkit_clean_flag_fuzz COMMAND ${DNFKIT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/flag_fuzz.py
                                               $<TARGET_FILE:dnfkit>)
  # About 4 s in release; each of its 225 runs starts a sanitized process in the ASan build.
  if(DNFKIT_SANITIZE)
    set_tests_properties(dnfkit_clean_flag_fuzz PROPERTIES TIMEOUT 900)
  else()
    set_tests_properties(dnfkit_clean_flag_fuzz PROPERTIES TIMEOUT 60)
  endif()
  add_test(NAME dnfkit_report_renders COMMAND ${DNFKIT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_report.py
                                              $<TARGET_FILE:dnfkit>)
  # 24 cleaning runs of real recordings: seconds in release, minutes under
  # the sanitizers, which gain nothing here that the report test lacks.
  if(NOT DNFKIT_SANITIZE)
    add_test(NAME dnfkit_p300_benchmark_real_data
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/p300_benchmark.sh $<TARGET_FILE:dnfkit>
                     ${DNFKIT_SHARED_DATASETS} ${DNFKIT_PYTHON})
    set_tests_properties(dnfkit_p300_benchmark_real_data PROPERTIES SKIP_RETURN_CODE 77)
  endif()
  add_test(NAME dnfkit_robot_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/robot_cli.sh $<TARGET_FILE:dnfkit>
                                          ${DNFKIT_PYTHON})
  if(DNFKIT_SANITIZE)
    # (dnfkit_clean_cli and dnfkit_channels_cli draw reports of what clean wrote.)
    set_tests_properties(dnfkit_report_renders dnfkit_robot_cli dnfkit_clean_cli dnfkit_channels_cli PROPERTIES
      ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizer/lsan.supp")
  endif()
  add_test(NAME dnfkitd_example_config_is_valid
           COMMAND dnfkitd --check --config ${PROJECT_SOURCE_DIR}/daemon/example.toml)
  add_test(NAME dnfkit_demo_runs COMMAND dnfkit demo --seconds 30)
  set_tests_properties(dnfkit_demo_runs PROPERTIES PASS_REGULAR_EXPRESSION "mains 49-51 Hz")
  add_test(NAME dnfkit_rejects_unknown_command COMMAND dnfkit frobnicate)
  set_tests_properties(dnfkit_rejects_unknown_command PROPERTIES WILL_FAIL TRUE)
endif()

# The committed golden vectors must be what the generator script produces
# with Debian's scipy and MNE (guards against stale or hand-edited files).
if(DNFKIT_SANITIZE)
  # Python and a downstream build gain nothing from sanitizers; the release
  # build runs them. The daemon's quick end-to-end part does: it exercises
  # the server, the configuration and the recorder under ASan/UBSan.
  if(DNFKIT_BUILD_TOOLS AND DNFKIT_REFERENCE_PYTHON AND _dnfkit_reference_missing EQUAL 0)
    add_test(NAME dnfkitd_end_to_end_quick
             COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon/end_to_end.py
                     $<TARGET_FILE:dnfkitd> $<TARGET_FILE:dnfkit> $<TARGET_FILE:attys-emulator> quick)
    # Issue 22 under ASan/UBSan: a full disk, restarts, the token deadline.
    add_test(NAME dnfkitd_recording_safety
             COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon/recording_safety.py
                     $<TARGET_FILE:dnfkitd> $<TARGET_FILE:dnfkit> $<TARGET_FILE:attys-emulator>)
  endif()
elseif(DNFKIT_REFERENCE_PYTHON AND _dnfkit_reference_missing EQUAL 0)
  add_test(NAME golden_vectors_reproducible
           COMMAND ${DNFKIT_REFERENCE_PYTHON} ${DNFKIT_REFERENCE_DIR}/generate.py
                   --check ${DNFKIT_REFERENCE_DIR})
  if(DNFKIT_BUILD_TOOLS)
    add_test(NAME dnfkit_analysis_matches_scipy_mne
             COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/analysis_check.py $<TARGET_FILE:dnfkit>)
  endif()
  if(DNFKIT_BUILD_TOOLS)
    # Emulator -> dnfkitd -> clients, on loopback and ptys; about 40 s of
    # real time. The sanitizer build runs the Attys link tests instead.
    add_test(NAME dnfkitd_end_to_end
             COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon/end_to_end.py
                     $<TARGET_FILE:dnfkitd> $<TARGET_FILE:dnfkit> $<TARGET_FILE:attys-emulator>)
    # Lossy links (issue 12): drops, a stall, LF-only lines, SIGTERM; about 30 s.
    add_test(NAME dnfkitd_live_gaps
             COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon/live_gaps.py
                     $<TARGET_FILE:dnfkitd> $<TARGET_FILE:dnfkit> $<TARGET_FILE:attys-emulator>)
    # Issue 22: a full disk, restarts that never overwrite, the token
    # deadline under a flood, configuration messages; about 40 s.
    add_test(NAME dnfkitd_recording_safety
             COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon/recording_safety.py
                     $<TARGET_FILE:dnfkitd> $<TARGET_FILE:dnfkit> $<TARGET_FILE:attys-emulator>)
    # Issue 24: [record] chains saved at shutdown and on SIGHUP, continued
    # from at start, refused where they do not fit; about 15 s.
    add_test(NAME dnfkitd_saved_chains
             COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon/saved_chains.py
                     $<TARGET_FILE:dnfkitd> $<TARGET_FILE:dnfkit>)
    # The soak and chaos benchmark's short version: 4 rounds, 2 kill -9, about 1 min.
    add_test(NAME dnfkitd_soak_short
             COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/soak.py
                     $<TARGET_FILE:dnfkitd> $<TARGET_FILE:dnfkit> $<TARGET_FILE:attys-emulator>
                     --minutes 1 --kills 2)
  endif()
elseif(DNFKIT_REQUIRE_REFERENCE_TOOLS)
  message(FATAL_ERROR "python3 with scipy, numpy and mne is needed for the golden-vector check "
                      "(run .ci/install-deps.sh)")
else()
  message(STATUS "python3 with scipy/numpy/mne not found: the golden-vector reproducibility test is not registered")
endif()

# Issue 26: dnfkitd's live view in Debian's chromium (chromedriver, python3-selenium):
# what the page shows against the TCP stream, and its bad-input cases (malformed
# HTTP, oversized and fragmented WebSocket messages, viewers that vanish), also
# under the sanitizers; about 40 s. The screenshot is left in this build folder.
if(DNFKIT_BUILD_TOOLS AND DNFKIT_REFERENCE_PYTHON)
  add_test(NAME dnfkitd_web_view
           COMMAND ${DNFKIT_REFERENCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon/web_view.py $<TARGET_FILE:dnfkitd>
                   ${DNFKIT_SHARED_DATASETS} ${PROJECT_BINARY_DIR}/web-view.png)
  set_tests_properties(dnfkitd_web_view PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240)
endif()

# The Python bindings (python/, issue 14): pytest with Debian's python3,
# the package from this build and the dnfkit command line of the same tree
# (every comparison is against it, never against stored numbers).
# Issue 38: libxdf (Debian's libxdf-dev), the reference reader that the XDF
# tests check dnfkit's own reader against (tests/python/test_xdf.py).
find_path(DNFKIT_LIBXDF_INCLUDE xdf.h)
find_library(DNFKIT_LIBXDF xdf)
if(DNFKIT_LIBXDF_INCLUDE AND DNFKIT_LIBXDF)
  add_executable(xdf_libxdf_dump io/xdf_libxdf_dump.cpp)
  target_include_directories(xdf_libxdf_dump SYSTEM PRIVATE ${DNFKIT_LIBXDF_INCLUDE})
  target_link_libraries(xdf_libxdf_dump PRIVATE ${DNFKIT_LIBXDF} nlohmann_json::nlohmann_json)
  set(_dnfkit_xdf_dump "DNFKIT_XDF_DUMP=$<TARGET_FILE:xdf_libxdf_dump>")
elseif(DNFKIT_REQUIRE_REFERENCE_TOOLS)
  message(FATAL_ERROR "libxdf-dev is needed to check the XDF reader against libxdf (run .ci/install-deps.sh)")
else()
  message(STATUS "libxdf not found: the XDF reader is not checked against it")
  set(_dnfkit_xdf_dump "")
endif()

set(_dnfkit_daemon "")
if(TARGET dnfkitd)
  set(_dnfkit_daemon "DNFKITD=$<TARGET_FILE:dnfkitd>")  # replays of the formats (tests/python/test_xdf.py)
endif()
if(TARGET dnfkit_python AND DNFKIT_BUILD_TOOLS)
  execute_process(COMMAND ${DNFKIT_PYTHON_INTERPRETER} -c "import pytest"
                  RESULT_VARIABLE _dnfkit_pytest_missing OUTPUT_QUIET ERROR_QUIET)
  if(_dnfkit_pytest_missing EQUAL 0)
    add_test(NAME python_bindings
             COMMAND ${DNFKIT_PYTHON_INTERPRETER} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python_bindings PROPERTIES
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;DNFKIT_TOOL=$<TARGET_FILE:dnfkit>;MPLBACKEND=Agg;${_dnfkit_xdf_dump};${_dnfkit_daemon}"
      TIMEOUT 300)
  else()
    message(STATUS "python3-pytest not found: the Python binding tests are not registered (run .ci/install-deps.sh)")
  endif()
endif()

# The installed package must be usable with find_package(dnfkit).
if(NOT DNFKIT_SANITIZE)
add_test(NAME package_install_and_consume
         COMMAND ${CMAKE_COMMAND}
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package-test
                 -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package
                 -DPYTHON=$<$<TARGET_EXISTS:dnfkit_python>:${DNFKIT_PYTHON_INTERPRETER}>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run.cmake)
endif()

if(DNFKIT_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# The documentation: drift, links, figures, the README's and docs/'s examples (tests/docs/).
if(DNFKIT_BUILD_TOOLS)
  add_subdirectory(docs)
endif()
