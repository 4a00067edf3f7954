# daemon/: dnfkitd, a thin composition of io sources and sinks around the
# dnf blocks (see README.md).
if(DNFKIT_BUILD_TOOLS)
  find_package(CLI11 CONFIG REQUIRED)
  find_package(nlohmann_json REQUIRED)
  pkg_check_modules(DAEMON_TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
  add_executable(dnfkitd dnfkitd.cpp config.cpp stream_server.cpp)
  target_link_libraries(dnfkitd PRIVATE dnfkit::io CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::DAEMON_TOMLPLUSPLUS
                                        Boost::headers Threads::Threads dnfkit_build_flags)
  install(TARGETS dnfkitd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
