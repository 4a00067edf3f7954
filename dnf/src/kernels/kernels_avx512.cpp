// The dense kernels for avx512 (flags in dnf/CMakeLists.txt).
#define DNFKIT_KERNEL_NS avx512
#define DNFKIT_KERNEL_NAME "avx512"
#define DNFKIT_VECTOR_BYTES 64
#define DNFKIT_VECTOR_REGISTERS 32
#define DNFKIT_SLEEF_EXP_D Sleef_expd8_u10avx512f
#define DNFKIT_SLEEF_EXP_F Sleef_expf16_u10avx512f
#define DNFKIT_SLEEF_VECTOR_D __m512d
#define DNFKIT_SLEEF_VECTOR_F __m512
#include "dense.inc"
