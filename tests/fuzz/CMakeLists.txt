# libFuzzer targets for every parser of outside input (docs/design/architecture.md, "Fuzzing").
# Configure with clang: -DCMAKE_CXX_COMPILER=clang++-14 -DDNFKIT_FUZZ=ON.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "DNFKIT_FUZZ needs clang's libFuzzer: configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()

# Every library of the project is built instrumented too (its targets all
# link dnfkit_build_flags), so that coverage guides the fuzzer into the
# parsers and ASan/UBSan check them. -O1 with assertions: fast enough to
# fuzz, and Eigen's and libstdc++'s bounds checks still fire. The warning
# set is GCC's; clang does not know -Wno-restrict.
target_compile_options(dnfkit_build_flags INTERFACE
  -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
  -O1 -g -D_GLIBCXX_ASSERTIONS -Wno-unknown-warning-option)
target_link_options(dnfkit_build_flags INTERFACE -fsanitize=fuzzer-no-link,address,undefined)

find_package(nlohmann_json REQUIRED)

# `cmake --build B --target dnfkit_fuzzers` builds these and what they link, nothing else.
add_custom_target(dnfkit_fuzzers)

# dnfkit_fuzzer(NAME [SOURCES ...] LINK ...): the executable fuzz_NAME from fuzz_NAME.cpp.
function(dnfkit_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp ${ARG_SOURCES})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LINK} dnfkit_build_flags)
  add_dependencies(dnfkit_fuzzers fuzz_${name})
endfunction()

dnfkit_fuzzer(table LINK dnfkit::io)
dnfkit_fuzzer(edf LINK dnfkit::io)
dnfkit_fuzzer(brainvision LINK dnfkit::io)
dnfkit_fuzzer(xdf LINK dnfkit::io)
dnfkit_fuzzer(sndfile LINK dnfkit::io)
dnfkit_fuzzer(attys_line LINK dnfkit::io)
dnfkit_fuzzer(chain_config LINK dnfkit::pipeline)
dnfkit_fuzzer(chain_load LINK dnfkit::pipeline)
dnfkit_fuzzer(network_load LINK dnfkit::dnf)
dnfkit_fuzzer(dnf_load LINK dnfkit::dnf)
dnfkit_fuzzer(controller_load LINK dnfkit::closed_loop)
# Lab Streaming Layer: what peers send (queries, requests and datagrams, samples, stream info).
dnfkit_fuzzer(lsl_query LINK dnfkit::lsl_private)
dnfkit_fuzzer(lsl_request LINK dnfkit::lsl_private)
dnfkit_fuzzer(lsl_samples LINK dnfkit::lsl_private)
dnfkit_fuzzer(lsl_stream_info LINK dnfkit::lsl_private)
# The daemon's configuration, with every source and sink type's reader (the
# daemon's library, instrumented as the others).
dnfkit_fuzzer(daemon_config LINK dnfkit_daemon)
dnfkit_fuzzer(metadata_request SOURCES ${PROJECT_SOURCE_DIR}/daemon/requests.cpp LINK nlohmann_json::nlohmann_json)
target_include_directories(fuzz_metadata_request PRIVATE ${PROJECT_SOURCE_DIR}/daemon)

# The seed corpora, written by the project's own writers (make_seeds.cpp).
add_executable(dnfkit_fuzz_seeds make_seeds.cpp)
target_link_libraries(dnfkit_fuzz_seeds PRIVATE dnfkit::pipeline dnfkit::lsl_private dnfkit::closed_loop dnfkit_build_flags)
add_dependencies(dnfkit_fuzzers dnfkit_fuzz_seeds)
