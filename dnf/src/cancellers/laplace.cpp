// The Laplace difference: the signal minus the mean of its references, each
// through the same pre-filter and delay (with one reference, inner minus
// ring: the surface Laplacian of a compound electrode).

#include "dnfkit/dnf/canceller.hpp"

namespace dnfkit::dnf {
namespace {

class Laplace final : public Canceller {
 public:
  void process(const Instant& in, std::span<double> out) override {
    double sum = 0.0;
    for (const double r : in.delayed_references) sum += r;
    out[0] = in.delayed - sum / static_cast<double>(in.delayed_references.size());
  }
  void archive(dsp::StateArchive&) override {}  // no state: the chain delays the references
};

constexpr std::string_view kColumns[] = {"laplace"};
const SettingSpec kSettings[] = {
    {"baselines", "laplace", SettingType::boolean, 0, "compute the Laplace difference", true},
};

}  // namespace

const CancellerType& laplace_type() {
  static const CancellerType type{
      "laplace", kColumns, kSettings, "baselines.laplace", [](const CancellerSettings&, const ChainShape&) {},
      [](const CancellerSettings&, const ChainShape&) -> std::unique_ptr<Canceller> { return std::make_unique<Laplace>(); },
      [](const ChainShape& s) { return static_cast<double>(s.references); },
      "Laplace", false, true};
  return type;
}

}  // namespace dnfkit::dnf
