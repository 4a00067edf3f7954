# dnfkit::datasets -- simulators and loaders for public data sets.
add_library(dnfkit_datasets src/glasgow.cpp src/simulator.cpp)
add_library(dnfkit::datasets ALIAS dnfkit_datasets)
set_target_properties(dnfkit_datasets PROPERTIES EXPORT_NAME datasets OUTPUT_NAME dnfkit_datasets
                                                 POSITION_INDEPENDENT_CODE ON)
target_include_directories(dnfkit_datasets PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The Glasgow loader reads its text tables through io (no cycle: io never
# uses datasets).
target_link_libraries(dnfkit_datasets PUBLIC dnfkit::dsp dnfkit::dnf PRIVATE dnfkit::io $<BUILD_INTERFACE:dnfkit_build_flags>)
install(TARGETS dnfkit_datasets EXPORT dnfkitTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
