# daemon/: dnfkitd, a thin composition of an io source, the pipeline's bank
# of cleaning chains and its sinks, the BDF+ recorder and the TCP stream
# (see README.md).

# The source types of [source] (source_types.hpp): a new one is its file in
# sources/ (globbed, as dnf/src/cancellers/ is) and its line in
# source_types.cpp. The configuration's fuzzer (tests/fuzz) compiles
# config.cpp with the same list.
file(GLOB DNFKIT_DAEMON_SOURCE_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sources/*.cpp)
set(DNFKIT_DAEMON_SOURCE_TYPES ${CMAKE_CURRENT_SOURCE_DIR}/source_types.cpp ${DNFKIT_DAEMON_SOURCE_FILES})
set(DNFKIT_DAEMON_SOURCE_TYPES "${DNFKIT_DAEMON_SOURCE_TYPES}" PARENT_SCOPE)

if(DNFKIT_BUILD_TOOLS)
  find_package(CLI11 CONFIG REQUIRED)
  find_package(nlohmann_json REQUIRED)
  # The daemon's parts as a library of their own, for dnfkitd and its tests:
  # the configuration with its source types, the pipeline with its sinks
  # (frame_sink.hpp: a new sink is its NAME_sink.cpp, globbed), the stream
  # server.
  # The live view's page ([web], web_sink.hpp), built into the binary.
  set(_web_files ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html ${CMAKE_CURRENT_SOURCE_DIR}/web/view.js
                 ${CMAKE_CURRENT_SOURCE_DIR}/web/view.css ${CMAKE_CURRENT_SOURCE_DIR}/web/refused.html)
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
                     COMMAND ${CMAKE_COMMAND} "-DFILES=${_web_files}" -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
                             -P ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake
                     DEPENDS ${_web_files} ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake VERBATIM)
  file(GLOB _sink_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_sink.cpp)
  add_library(dnfkit_daemon STATIC admission.cpp config.cpp ${DNFKIT_DAEMON_SOURCE_TYPES} ${_sink_files} pipeline.cpp
                                   requests.cpp stream_server.cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
  target_include_directories(dnfkit_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(dnfkit_daemon PUBLIC dnfkit::pipeline dnfkit::lsl nlohmann_json::nlohmann_json Boost::headers
                                              Threads::Threads PRIVATE dnfkit_build_flags)
  add_executable(dnfkitd dnfkitd.cpp)
  target_link_libraries(dnfkitd PRIVATE dnfkit_daemon CLI11::CLI11 dnfkit_build_flags)
  install(TARGETS dnfkitd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
