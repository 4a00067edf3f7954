// The dense kernels for avx2 (flags in dnf/CMakeLists.txt).
#define DNFKIT_KERNEL_NS avx2
#define DNFKIT_KERNEL_NAME "avx2"
#define DNFKIT_VECTOR_BYTES 32
#define DNFKIT_VECTOR_REGISTERS 16
#define DNFKIT_SLEEF_EXP_D Sleef_expd4_u10avx2
#define DNFKIT_SLEEF_EXP_F Sleef_expf8_u10avx2
#define DNFKIT_SLEEF_VECTOR_D __m256d
#define DNFKIT_SLEEF_VECTOR_F __m256
#include "dense.inc"
