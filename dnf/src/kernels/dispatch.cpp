#include <atomic>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "dnfkit/dnf/kernels.hpp"

namespace dnfkit::dnf::kernels {
namespace baseline {
extern const KernelSet kTable;
}
#if DNFKIT_X86_KERNELS
namespace avx2 {
extern const KernelSet kTable;
}
namespace avx512 {
extern const KernelSet kTable;
}
#endif

namespace {

bool cpu_runs(Isa isa) {
#if DNFKIT_X86_KERNELS
  // libgcc's checks include the OS's support for the wider registers
  // (XCR0); the init makes them valid even before constructors have run.
  __builtin_cpu_init();
  switch (isa) {
    case Isa::baseline: return true;
    case Isa::avx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case Isa::avx512: return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma");
  }
  return false;
#else
  return isa == Isa::baseline;
#endif
}

Isa initial_isa() {
  if (const char* forced = std::getenv("DNFKIT_ISA"); forced && *forced) {
    const Isa isa = parse_isa(forced);  // a typo must not silently run another set
    if (!supported(isa)) {
      throw std::invalid_argument("DNFKIT_ISA=" + std::string(forced) + ": not supported by this CPU or build");
    }
    return isa;
  }
  const auto all = supported_isas();
  return all.back();
}

std::atomic<const KernelSet*>& active_set() {
  static std::atomic<const KernelSet*> set{built(initial_isa())};
  return set;
}

}  // namespace

std::string_view to_string(Isa isa) {
  switch (isa) {
    case Isa::baseline: return "baseline";
    case Isa::avx2: return "avx2";
    case Isa::avx512: return "avx512";
  }
  return "unknown";
}

Isa parse_isa(std::string_view name) {
  for (Isa isa : {Isa::baseline, Isa::avx2, Isa::avx512}) {
    if (name == to_string(isa)) return isa;
  }
  throw std::invalid_argument("instruction set '" + std::string(name) + "': expected baseline, avx2 or avx512");
}

const KernelSet* built(Isa isa) {
  switch (isa) {
    case Isa::baseline: return &baseline::kTable;
#if DNFKIT_X86_KERNELS
    case Isa::avx2: return &avx2::kTable;
    case Isa::avx512: return &avx512::kTable;
#else
    default: return nullptr;
#endif
  }
  return nullptr;
}

bool supported(Isa isa) { return cpu_runs(isa) && built(isa) != nullptr; }

std::vector<Isa> supported_isas() {
  std::vector<Isa> all;
  for (Isa isa : {Isa::baseline, Isa::avx2, Isa::avx512}) {
    if (supported(isa)) all.push_back(isa);
  }
  return all;
}

Isa active_isa() {
  const KernelSet* set = active_set().load(std::memory_order_acquire);
  for (Isa isa : {Isa::baseline, Isa::avx2, Isa::avx512}) {
    if (built(isa) == set) return isa;
  }
  return Isa::baseline;
}

void use_isa(Isa isa) {
  if (!supported(isa)) {
    throw std::invalid_argument("instruction set " + std::string(to_string(isa)) + " is not supported by this CPU or build");
  }
  active_set().store(built(isa), std::memory_order_release);
}

template <>
const Dense<double>& active<double>() {
  return active_set().load(std::memory_order_acquire)->f64;
}
template <>
const Dense<float>& active<float>() {
  return active_set().load(std::memory_order_acquire)->f32;
}

}  // namespace dnfkit::dnf::kernels
