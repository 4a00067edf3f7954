# The `dnfkit` command line: thin compositions of the library blocks.
find_package(CLI11 CONFIG REQUIRED)
add_executable(dnfkit dnfkit.cpp demo.cpp)
target_link_libraries(dnfkit PRIVATE dnfkit::dsp CLI11::CLI11 dnfkit_build_flags)
install(TARGETS dnfkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
