# dnfkit::io -- sources and sinks: files (text tables, audio, EDF).
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
add_library(dnfkit_io
  src/atomic_file.cpp
  src/recording.cpp
  src/table.cpp)
add_library(dnfkit::io ALIAS dnfkit_io)
set_target_properties(dnfkit_io PROPERTIES EXPORT_NAME io OUTPUT_NAME dnfkit_io POSITION_INDEPENDENT_CODE ON)
target_include_directories(dnfkit_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dnfkit_io PUBLIC dnfkit::dsp dnfkit::dnf
                                PRIVATE PkgConfig::SNDFILE edf $<BUILD_INTERFACE:dnfkit_build_flags>)
install(TARGETS dnfkit_io EXPORT dnfkitTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
