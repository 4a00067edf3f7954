// The dense kernels for baseline (flags in dnf/CMakeLists.txt).
#define DNFKIT_KERNEL_NS baseline
#define DNFKIT_KERNEL_NAME "baseline"
#define DNFKIT_VECTOR_BYTES 16
#define DNFKIT_VECTOR_REGISTERS 16
#define DNFKIT_SLEEF_TANH_D Sleef_tanhd2_u35sse2
#define DNFKIT_SLEEF_TANH_F Sleef_tanhf4_u35sse2
#define DNFKIT_SLEEF_VECTOR_D __m128d
#define DNFKIT_SLEEF_VECTOR_F __m128
#include "dense.inc"
