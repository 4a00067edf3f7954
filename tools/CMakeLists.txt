# The `dnfkit` command line: thin compositions of the library blocks.
find_package(CLI11 CONFIG REQUIRED)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
add_executable(dnfkit dnfkit.cpp clean.cpp demo.cpp quality.cpp sim.cpp)
target_link_libraries(dnfkit PRIVATE dnfkit::io dnfkit::datasets CLI11::CLI11 PkgConfig::TOMLPLUSPLUS
                                     Threads::Threads dnfkit_build_flags)
install(TARGETS dnfkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
