#pragma once
// Transitional: the whole-recording run moved to dnfkit::pipeline.
#include "dnfkit/pipeline/chain.hpp"

namespace dnfkit::tools {
using pipeline::CleanedRecording;
using pipeline::column;
inline CleanedRecording clean(const dnf::CancellerConfig& config, std::span<const double> signal,
                              std::span<const double> reference, std::span<const double> trigger) {
  return pipeline::clean(pipeline::ChainConfig{config}, signal, reference, trigger);
}
}  // namespace dnfkit::tools
