# The `dnfkit` command line: thin compositions of the library blocks.
find_package(CLI11 CONFIG REQUIRED)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(nlohmann_json REQUIRED)
add_executable(dnfkit dnfkit.cpp analysis.cpp clean.cpp demo.cpp p300.cpp psd.cpp quality.cpp sim.cpp snr.cpp
                      snr_summary.cpp)
target_link_libraries(dnfkit PRIVATE dnfkit::io dnfkit::datasets CLI11::CLI11 PkgConfig::TOMLPLUSPLUS nlohmann_json::nlohmann_json
                                     Threads::Threads dnfkit_build_flags)
install(TARGETS dnfkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
