// The per-sample paths never allocate. Counted two ways: a replaced global
// operator new (std containers, in every build) and Eigen's own malloc check
// (EIGEN_RUNTIME_NO_MALLOC is defined for dnfkit::dnf; its assertion is
// active in builds without NDEBUG, such as the sanitizer build in CI).
// AddressSanitizer owns operator new there, so the count runs in the
// release build only.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cmath>
#include <new>

#include "dnfkit/dnf/noise_canceller.hpp"

namespace {
std::atomic<std::size_t> allocations{0};
}

#ifndef __SANITIZE_ADDRESS__
void* operator new(std::size_t n) {
  ++allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

TEST(NoAllocation, CleaningChainPerSample) {
  auto config = dnfkit::dnf::CancellerConfig::defaults_for(250.0);
  config.dnf.warmup = 10;  // learn from the start: backprop is on the path
  config.dnf.layers = 6;
  dnfkit::dnf::NoiseCanceller chain(config);
  for (int i = 0; i < 100; ++i) (void)chain.process(std::sin(i * 0.1), std::cos(i * 0.3));
  const std::size_t before = allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < 2000; ++i) (void)chain.process(std::sin(i * 0.1), std::cos(i * 0.3), i % 250 == 0);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(allocations.load(), before);
  EXPECT_GT(chain.dnf().weight_distance(0), 0.0);
}

#include "dnfkit/closed_loop/learning_rules.hpp"

TEST(NoAllocation, ClosedLoopRulesPerStep) {
  using namespace dnfkit::dnf;
  using namespace dnfkit::closed_loop;
  NetworkConfig nc{.inputs = 24, .layers = {{11, Activation::shifted_logistic}, {11, Activation::shifted_logistic},
                                            {3, Activation::shifted_logistic}}};
  for (const auto rule : {LearningRule::cldl, LearningRule::sar, LearningRule::pam, LearningRule::fcl, LearningRule::echo}) {
    Network net(nc);
    std::vector<double> x(24);
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.3 * static_cast<double>(i));
    (void)net.forward(x);
    (void)learn(net, {.rule = rule, .eta = 0.01}, 0.3);
    const std::size_t before = allocations.load();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int step = 0; step < 50; ++step) {
      (void)net.forward(x);
      (void)learn(net, {.rule = rule, .eta = 0.01, .sar_sign_at_update = step % 2 == 0}, 0.3 * std::cos(step), 1.5);
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(allocations.load(), before) << to_string(rule);
  }
}
