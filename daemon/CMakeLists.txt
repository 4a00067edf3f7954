# daemon/: dnfkitd, a thin composition of an io source, the pipeline's bank
# of cleaning chains, the BDF+ recorder and the TCP stream (see README.md).
if(DNFKIT_BUILD_TOOLS)
  find_package(CLI11 CONFIG REQUIRED)
  find_package(nlohmann_json REQUIRED)
  add_executable(dnfkitd dnfkitd.cpp config.cpp stream_server.cpp)
  target_link_libraries(dnfkitd PRIVATE dnfkit::pipeline CLI11::CLI11 nlohmann_json::nlohmann_json
                                        Boost::headers Threads::Threads dnfkit_build_flags)
  install(TARGETS dnfkitd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
