// The dense kernels for the baseline (flags in dnf/CMakeLists.txt: none,
// the build's defaults).
#define DNFKIT_KERNEL_NS baseline
#define DNFKIT_KERNEL_NAME "baseline"
#define DNFKIT_VECTOR_BYTES 16
#define DNFKIT_VECTOR_REGISTERS 16
#if defined(__x86_64__)
#define DNFKIT_SLEEF_EXP_D Sleef_expd2_u10sse2
#define DNFKIT_SLEEF_EXP_F Sleef_expf4_u10sse2
#define DNFKIT_SLEEF_VECTOR_D __m128d
#define DNFKIT_SLEEF_VECTOR_F __m128
#elif defined(__aarch64__)
#define DNFKIT_SLEEF_EXP_D Sleef_expd2_u10advsimd
#define DNFKIT_SLEEF_EXP_F Sleef_expf4_u10advsimd
#define DNFKIT_SLEEF_VECTOR_D float64x2_t
#define DNFKIT_SLEEF_VECTOR_F float32x4_t
#endif
#include "dense.inc"
