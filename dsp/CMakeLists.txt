# dnfkit::dsp -- streaming filters, adaptive filters, spectra, averaging.
add_library(dnfkit_dsp
  src/biquad.cpp
  src/butterworth.cpp
  src/epochs.cpp
  src/fir.cpp
  src/lms.cpp
  src/quality.cpp
  src/welch.cpp
  src/window.cpp)
add_library(dnfkit::dsp ALIAS dnfkit_dsp)
set_target_properties(dnfkit_dsp PROPERTIES EXPORT_NAME dsp OUTPUT_NAME dnfkit_dsp
                                            POSITION_INDEPENDENT_CODE ON)
target_compile_features(dnfkit_dsp PUBLIC cxx_std_20)
target_include_directories(dnfkit_dsp PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dnfkit_dsp PRIVATE PkgConfig::FFTW3 $<BUILD_INTERFACE:dnfkit_build_flags>)

install(TARGETS dnfkit_dsp EXPORT dnfkitTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
