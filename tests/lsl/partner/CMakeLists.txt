# The liblsl side of the interoperability tests: built by tests/lsl/interop.py
# against the liblsl it builds from ../shared/vendor (CMAKE_PREFIX_PATH),
# never by dnfkit's build.
cmake_minimum_required(VERSION 3.25)
project(dnfkit_lsl_partner LANGUAGES CXX)
find_package(LSL REQUIRED)
add_executable(partner partner.cpp)
target_compile_features(partner PRIVATE cxx_std_20)
target_include_directories(partner PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(partner PRIVATE LSL::lsl)
