cmake_minimum_required(VERSION 3.25)
project(dnfkit VERSION 0.1.0
        DESCRIPTION "Streaming signal processing and the Deep Neuronal Filter"
        LANGUAGES CXX)

# Options ---------------------------------------------------------------------
option(DNFKIT_BUILD_TESTS      "Build the unit tests (ctest)"                   ${PROJECT_IS_TOP_LEVEL})
option(DNFKIT_BUILD_BENCHMARKS "Build the Google Benchmark programs"            ${PROJECT_IS_TOP_LEVEL})
option(DNFKIT_BUILD_TOOLS      "Build the dnfkit command line"                  ${PROJECT_IS_TOP_LEVEL})
option(DNFKIT_NATIVE           "Tune for this CPU (-march=native); benchmarks only, never for release builds" OFF)
option(DNFKIT_SANITIZE         "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(DNFKIT_FUZZ             "Build the libFuzzer targets (clang; instruments every library)" OFF)
option(DNFKIT_REQUIRE_REFERENCE_TOOLS
       "Fail configuration when python3 with scipy and MNE (the golden-vector generators) is missing" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(Threads REQUIRED)
# Header-only parts: Boost.Math (test distributions), later Boost.Asio.
find_package(Boost 1.74 REQUIRED)

# Compile flags for the project's own targets only: warnings are errors here,
# but never leak to users who link against the installed library.
add_library(dnfkit_build_flags INTERFACE)
target_compile_options(dnfkit_build_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  -Wdouble-promotion -Wformat=2 -Werror
  # -Wnull-dereference is left out and -Wrestrict turned off: GCC 12 reports
  # them inside libstdc++ (streambuf; string concatenation, GCC bug 105329)
  # for ordinary code.
  -Wno-restrict
  # Configs are aggregates with defaults, filled with designated initialisers
  # that name only what differs; -Wextra would flag every omitted field.
  -Wno-missing-field-initializers)
if(DNFKIT_NATIVE)
  # GCC 12's AVX-512 intrinsics, as Eigen uses them, trip
  # -Wmaybe-uninitialized inside the compiler's own headers.
  target_compile_options(dnfkit_build_flags INTERFACE -march=native -Wno-maybe-uninitialized)
endif()
if(DNFKIT_SANITIZE)
  # libstdc++'s bounds checks too: an out-of-range operator[] on a vector
  # (a delay line sized for other settings, say) aborts instead of reading on.
  target_compile_options(dnfkit_build_flags INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -D_GLIBCXX_ASSERTIONS)
  target_link_options(dnfkit_build_flags INTERFACE -fsanitize=address,undefined)
endif()

# dnfkit_library(NAME SOURCES... LINK ...): a library dnfkit::NAME with the
# project's include layout, warnings, and install/export rules.
function(dnfkit_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(dnfkit_${name} ${ARG_SOURCES})
  add_library(dnfkit::${name} ALIAS dnfkit_${name})
  set_target_properties(dnfkit_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME dnfkit_${name}
                                                  POSITION_INDEPENDENT_CODE ON)
  target_compile_features(dnfkit_${name} PUBLIC cxx_std_20)
  target_include_directories(dnfkit_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(dnfkit_${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE} $<BUILD_INTERFACE:dnfkit_build_flags>)
  install(TARGETS dnfkit_${name} EXPORT dnfkitTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

add_subdirectory(dsp)
add_subdirectory(dnf)
add_subdirectory(io)
add_subdirectory(lsl)
add_subdirectory(pipeline)
add_subdirectory(datasets)
add_subdirectory(closed_loop)
# The Python bindings (DNFKIT_BUILD_PYTHON, on when pybind11 and numpy are found).
add_subdirectory(python)
add_subdirectory(daemon)
if(DNFKIT_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

if(DNFKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DNFKIT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Installation and the CMake package ------------------------------------------
install(EXPORT dnfkitTargets
        NAMESPACE dnfkit::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dnfkit)

file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/dnfkitConfig.cmake.in [==[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(PkgConfig)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(SLEEF REQUIRED IMPORTED_TARGET sleef)
find_dependency(Eigen3 3.3 NO_MODULE)
find_dependency(Boost 1.74)
find_dependency(Threads)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
include("${CMAKE_CURRENT_LIST_DIR}/dnfkitTargets.cmake")
check_required_components(dnfkit)
]==])
configure_package_config_file(
  ${CMAKE_CURRENT_BINARY_DIR}/dnfkitConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/dnfkitConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dnfkit)
write_basic_package_version_file(
  ${CMAKE_CURRENT_BINARY_DIR}/dnfkitConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dnfkitConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/dnfkitConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dnfkit)
