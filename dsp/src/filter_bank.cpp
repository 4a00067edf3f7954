#include "dnfkit/dsp/filter_bank.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "dnfkit/dsp/format.hpp"

namespace dnfkit::dsp {

void FilterBankConfig::validate() const {
  if (filters == 0) throw std::invalid_argument("filter bank: needs at least one filter");
  if (filters > 1'000'000) {
    throw std::invalid_argument("filter bank: " + std::to_string(filters) + " filters, at most 1000000");
  }
  if (!std::isfinite(longest_period) || !std::isfinite(shortest_period) || shortest_period < 2.0 ||
      longest_period < shortest_period) {
    throw std::invalid_argument("filter bank: periods " + format_number(longest_period) + " .. " +
                                format_number(shortest_period) + " steps must satisfy 2 <= shortest <= longest");
  }
  if (type == FilterBankType::resonator && !(q > 0.5 && std::isfinite(q))) {
    throw std::invalid_argument("filter bank: q " + format_number(q) + " must exceed 0.5 (a resonator)");
  }
}

std::vector<double> FilterBankConfig::periods() const {
  std::vector<double> p(filters);
  for (std::size_t i = 0; i < filters; ++i) {
    const double t = filters == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(filters - 1);
    p[i] = longest_period + t * (shortest_period - longest_period);
  }
  return p;
}

SecondOrderSection resonator_section(double period, double q) {
  const double f = 1.0 / period;
  const double r = std::exp(-std::numbers::pi * f / q);
  const double w = 2.0 * std::numbers::pi * f * std::sqrt(1.0 - 1.0 / (4.0 * q * q));
  const double a1 = -2.0 * r * std::cos(w), a2 = r * r;
  return {1.0 + a1 + a2, 0.0, 0.0, 1.0, a1, a2};
}

FilterBank::FilterBank(const FilterBankConfig& config)
    : config_(config), size_(config.filters), history_(1) {
  config_.validate();
  const auto periods = config_.periods();
  if (config_.type == FilterBankType::resonator) {
    for (const double p : periods) resonators_.emplace_back(std::vector{resonator_section(p, config_.q)});
  } else {
    for (const double p : periods) delays_.push_back(static_cast<std::size_t>(std::lround(p)));
    history_ = DelayLine<double>(delays_.front() + 1);
  }
}

void FilterBank::filter(double x, std::span<double> out) {
  if (out.size() != size_) throw std::invalid_argument("filter bank: output span of the wrong size");
  if (config_.type == FilterBankType::resonator) {
    for (std::size_t i = 0; i < size_; ++i) out[i] = resonators_[i].filter(x);
  } else {
    history_.push(std::isfinite(x) ? x : 0.0);
    for (std::size_t i = 0; i < size_; ++i) out[i] = history_[delays_[i]];
  }
}

void FilterBank::reset() {
  for (auto& r : resonators_) r.reset();
  history_.reset();
}

std::vector<double> FilterBank::memory() const {
  std::vector<double> m;
  if (config_.type == FilterBankType::resonator) {
    for (const auto& r : resonators_) {
      const auto z = r.memory();
      m.insert(m.end(), z.begin(), z.end());
    }
  } else {
    const auto h = history_.newest_first();
    m.assign(h.rbegin(), h.rend());  // oldest first, to be pushed back in order
  }
  return m;
}

void FilterBank::set_memory(std::span<const double> memory) {
  if (config_.type == FilterBankType::resonator) {
    if (memory.size() != 2 * resonators_.size()) throw std::invalid_argument("filter bank: memory of the wrong size");
    for (std::size_t i = 0; i < resonators_.size(); ++i) resonators_[i].set_memory(memory.subspan(2 * i, 2));
  } else {
    if (memory.size() != history_.size()) throw std::invalid_argument("filter bank: memory of the wrong size");
    for (const double v : memory) history_.push(v);
  }
}

}  // namespace dnfkit::dsp
