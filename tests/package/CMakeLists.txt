# A downstream project: finds the installed dnfkit and builds against it.
cmake_minimum_required(VERSION 3.25)
project(dnfkit_consumer LANGUAGES CXX)
find_package(dnfkit 0.1 REQUIRED CONFIG)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE dnfkit::dsp dnfkit::dnf dnfkit::io)
# io alone must build without Eigen's include path or dnf's malloc hook
# (io_only_consumer.cpp checks both at compile time).
add_executable(io_only_consumer io_only_consumer.cpp)
target_link_libraries(io_only_consumer PRIVATE dnfkit::io)
