# daemon/: dnfkitd, a thin composition of an io source, the pipeline's bank
# of cleaning chains and its sinks, the BDF+ recorder and the TCP stream
# (see README.md).

# The source types of [source] (source_types.hpp): a new one is its file in
# sources/ (globbed, as dnf/src/cancellers/ is) and its line in
# source_types.cpp.
file(GLOB DNFKIT_DAEMON_SOURCE_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sources/*.cpp)
set(DNFKIT_DAEMON_SOURCE_TYPES ${CMAKE_CURRENT_SOURCE_DIR}/source_types.cpp ${DNFKIT_DAEMON_SOURCE_FILES})

# The sink types (sink_types.hpp): a new one is its file (or folder) under
# sinks/, globbed, and its line in sink_types.cpp.
file(GLOB_RECURSE _sink_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sinks/*.cpp)

# The live view's page ([web], sinks/web/web_sink.hpp), built into the binary.
set(_web_dir ${CMAKE_CURRENT_SOURCE_DIR}/sinks/web)
set(_web_files ${_web_dir}/index.html ${_web_dir}/view.js ${_web_dir}/view.css ${_web_dir}/refused.html)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
                   COMMAND ${CMAKE_COMMAND} "-DFILES=${_web_files}" -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
                           -P ${_web_dir}/embed.cmake
                   DEPENDS ${_web_files} ${_web_dir}/embed.cmake VERBATIM)

# The daemon's parts as a library of their own, for dnfkitd, its tests, the
# configuration's fuzzer and `dnfkit clean --config` (which asks it for the
# daemon's tables): the configuration with its source and sink types, the
# pipeline, the stream server. Built only where something links it.
find_package(nlohmann_json REQUIRED)
add_library(dnfkit_daemon STATIC EXCLUDE_FROM_ALL admission.cpp config.cpp ${DNFKIT_DAEMON_SOURCE_TYPES} sink_types.cpp
                                 ${_sink_files} pipeline.cpp requests.cpp stream_server.cpp
                                 ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
target_include_directories(dnfkit_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dnfkit_daemon PUBLIC dnfkit::pipeline dnfkit::lsl nlohmann_json::nlohmann_json Boost::headers
                                            Threads::Threads PRIVATE dnfkit_build_flags)

if(DNFKIT_BUILD_TOOLS)
  find_package(CLI11 CONFIG REQUIRED)
  add_executable(dnfkitd dnfkitd.cpp)
  target_link_libraries(dnfkitd PRIVATE dnfkit_daemon CLI11::CLI11 dnfkit_build_flags)
  install(TARGETS dnfkitd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
