# The `dnfkit` command line: thin compositions of the library blocks.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json REQUIRED)
add_executable(dnfkit dnfkit.cpp analysis.cpp bids.cpp clean.cpp clean_columns.cpp clean_options.cpp clean_summary.cpp demo.cpp lsl.cpp
                      p300.cpp p300_benchmark.cpp psd.cpp plot.cpp quality.cpp quality_families.cpp report.cpp robot.cpp robot_experiments.cpp
                      sim.cpp snr.cpp snr_summary.cpp)
# PLplot draws the report figures (its cairo driver for PNG and SVG).
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
target_link_libraries(dnfkit PRIVATE dnfkit::pipeline dnfkit_daemon dnfkit::lsl dnfkit::datasets dnfkit::closed_loop CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::PLPLOT
                                     Threads::Threads dnfkit_build_flags)
# `dnfkit --version` and the derivatives' GeneratedBy: the project's version.
set_source_files_properties(dnfkit.cpp bids.cpp PROPERTIES COMPILE_DEFINITIONS "DNFKIT_VERSION=\"${PROJECT_VERSION}\"")
add_executable(attys-emulator attys_emulator.cpp)
target_link_libraries(attys-emulator PRIVATE dnfkit::io dnfkit::datasets CLI11::CLI11 Threads::Threads dnfkit_build_flags)
install(TARGETS dnfkit attys-emulator RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
