# dnfkit::dnf -- networks, learning rules, the Deep Neuronal Filter.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(dnfkit_dnf
  src/activation.cpp
  src/backprop.cpp
  src/deep_neuronal_filter.cpp
  src/network.cpp
  src/noise_canceller.cpp)
add_library(dnfkit::dnf ALIAS dnfkit_dnf)
set_target_properties(dnfkit_dnf PROPERTIES EXPORT_NAME dnf OUTPUT_NAME dnfkit_dnf POSITION_INDEPENDENT_CODE ON)
target_include_directories(dnfkit_dnf PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dnfkit_dnf PUBLIC dnfkit::dsp Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:dnfkit_build_flags>)

install(TARGETS dnfkit_dnf EXPORT dnfkitTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
