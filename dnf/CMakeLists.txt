# dnfkit::dnf -- networks, learning rules, the Deep Neuronal Filter.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# SLEEF: the vector exp under the kernels' tanh (a private dependency of dnf).
pkg_check_modules(SLEEF REQUIRED IMPORTED_TARGET sleef)
# Each baseline canceller is one file in src/cancellers/ (and its line in
# src/canceller_registry.cpp): a new one needs no edit here.
file(GLOB DNFKIT_CANCELLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cancellers/*.cpp)
dnfkit_library(dnf
  SOURCES src/activation.cpp src/backprop.cpp src/deep_neuronal_filter.cpp src/dnf_fields.cpp src/network.cpp src/signal_guard.cpp src/canceller_registry.cpp ${DNFKIT_CANCELLER_SOURCES}
          src/noise_canceller.cpp src/text_format.cpp src/kernels/dispatch.cpp src/kernels/kernels_baseline.cpp src/worker_pool.cpp
  PUBLIC dnfkit::dsp Eigen3::Eigen Threads::Threads
  PRIVATE PkgConfig::SLEEF)
# Lets tests forbid Eigen heap allocation on the per-sample path (a flag
# check on Eigen's malloc; defined for every user so all units agree).
target_compile_definitions(dnfkit_dnf PUBLIC EIGEN_RUNTIME_NO_MALLOC)
# Weights on 64-byte (cache-line) boundaries whatever the build's SIMD: the
# AVX-512 kernels store whole lines then, and the speed no longer depends on
# where the heap happened to put a matrix (defined for every user, so that
# all units agree on Eigen's layout).
target_compile_definitions(dnfkit_dnf PUBLIC EIGEN_MAX_ALIGN_BYTES=64)

# Runtime dispatch (dnfkit/dnf/kernels.hpp): the dense kernels once more for
# each wider instruction set, with that set's flags on that file only. The
# FMA sets contract a * b + c into one instruction (the ISO default is off).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(dnfkit_dnf PRIVATE src/kernels/kernels_avx2.cpp src/kernels/kernels_avx512.cpp)
  set_source_files_properties(src/kernels/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast")
  set_source_files_properties(src/kernels/kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mfma;-ffp-contract=fast")
  target_compile_definitions(dnfkit_dnf PRIVATE DNFKIT_X86_KERNELS=1)
else()
  target_compile_definitions(dnfkit_dnf PRIVATE DNFKIT_X86_KERNELS=0)
endif()
