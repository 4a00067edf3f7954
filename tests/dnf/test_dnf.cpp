#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dnf/deep_neuronal_filter.hpp"
#include "dnfkit/dnf/dnf_fields.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dnf/worker_pool.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "support/reference.hpp"

using namespace dnfkit;

namespace {
// One channel of a bank (a function: GCC 12 warns wrongly about nested
// initialiser lists of vectors).
dnfkit::dnf::BankChannel channel(std::size_t signal, std::size_t reference, const dnfkit::dnf::CancellerConfig& config,
                                 bool single = false) {
  dnfkit::dnf::BankChannel c;
  c.route.signal = signal;
  c.route.references = {reference};
  c.config = config;
  c.single_precision = single;
  return c;
}

// A chain's row by column name (the fixed ones by index).
double col(const dnfkit::dnf::NoiseCanceller& chain, std::span<const double> row, std::string_view name) {
  const auto i = chain.index_of(name);
  if (!i) throw std::runtime_error("no column " + std::string(name));
  return row[*i];
}
}  // namespace
using namespace dnfkit::dnf;

namespace {

double power(std::span<const double> x) {
  double s = 0.0;
  for (double v : x) s += v * v;
  return s / static_cast<double>(x.size());
}

}  // namespace

TEST(DnfConfig, FunnelLayerSizes) {
  // taps 100, 6 layers: b = 100^(1/5) = 2.512 -> 100, 40, 16, 7 (6.31), 3 (2.51), 1.
  const DnfConfig c{.taps = 100, .layers = 6};
  EXPECT_EQ(c.layer_sizes(), (std::vector<std::size_t>{100, 40, 16, 7, 3, 1}));
  EXPECT_EQ((DnfConfig{.taps = 50, .layers = 1}.layer_sizes()), (std::vector<std::size_t>{1}));
  EXPECT_EQ((DnfConfig{.taps = 8, .layers = 4}.layer_sizes()), (std::vector<std::size_t>{8, 4, 2, 1}));
  EXPECT_THROW(DeepNeuronalFilter({.taps = 0}), std::invalid_argument);
  EXPECT_THROW(DeepNeuronalFilter({.taps = 10, .learning_rate = -1.0}), std::invalid_argument);
}

// Output n is signal[n - D] - remover: with learning off and a zero
// reference the remover is 0, so the output is the input delayed by D.
TEST(DeepNeuronalFilter, DelaysTheSignalByExactlyD) {
  for (std::size_t taps : {1u, 10u, 51u}) {
    DeepNeuronalFilter f({.taps = taps, .learning_rate = 0.0});
    ASSERT_EQ(f.delay(), taps / 2);
    for (int n = 0; n < 200; ++n) {
      const double out = f.filter(static_cast<double>(n), 0.0);
      ASSERT_EQ(out, n >= static_cast<int>(taps / 2) ? static_cast<double>(n - static_cast<int>(taps / 2)) : 0.0);
      ASSERT_EQ(f.delayed_signal(), out);
      ASSERT_EQ(f.error(), out);
    }
  }
  DeepNeuronalFilter custom({.taps = 10, .signal_delay = 7, .learning_rate = 0.0});
  EXPECT_EQ(custom.delay(), 7u);
}

TEST(DeepNeuronalFilter, DeterministicForASeed) {
  const auto s = test::splitmix64_uniform(1, 3000), r = test::splitmix64_uniform(2, 3000);
  DeepNeuronalFilter a({.taps = 20, .seed = 5}), b({.taps = 20, .seed = 5}), c({.taps = 20, .seed = 6});
  double diff = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double ya = a.filter(s[i] + r[i], r[i]);
    ASSERT_EQ(ya, b.filter(s[i] + r[i], r[i]));
    diff += std::abs(ya - c.filter(s[i] + r[i], r[i]));
  }
  EXPECT_GT(diff, 0.0);
}

// Improvement 1: a tanh output neuron caps the remover at +-1 in the net's
// units. With noise 3 sin(wt), the best a capped remover can do is
// clip(3 sin, -1, 1), which leaves a fixed part of the noise power; a
// linear output removes practically all of it.
TEST(DeepNeuronalFilter, LinearOutputRemovesNoiseBeyondTanhRange) {
  const auto run = [](Activation out) {
    DeepNeuronalFilter f({.taps = 8, .layers = 3, .learning_rate = 0.05, .output_activation = out, .normalise = false});
    std::vector<double> y;
    for (int n = 0; n < 40000; ++n) {
      const double ref = std::sin(2 * std::numbers::pi * 13.0 * n / 250.0);
      y.push_back(f.filter(3.0 * ref, ref));
    }
    return power(std::span<const double>(y).last(5000)) / 4.5;  // noise power 9/2
  };
  double floor = 0.0;  // mean (3 sin - clip(3 sin))^2 over a period, / 4.5
  for (int i = 0; i < 100000; ++i) {
    const double v = 3.0 * std::sin(2 * std::numbers::pi * i / 100000.0);
    floor += std::pow(v - std::clamp(v, -1.0, 1.0), 2) / 100000.0 / 4.5;
  }
  EXPECT_GT(run(Activation::tanh), 0.99 * floor);
  EXPECT_LT(run(Activation::linear), 1e-3);
}

// Improvement 2: with normalisation the same recording in volts and in
// microvolts gives the same cleaned signal up to the factor 1e6 (to
// rounding: the units enter only through running RMS values that scale
// exactly; 1e-9 of the RMS leaves room for rounding amplified by learning).
TEST(NoiseCanceller, AmplitudeInvariantWithNormalisation) {
  const auto rec = datasets::simulate({.seconds = 20.0, .seed = 3});
  auto config = CancellerConfig::defaults_for(rec.fs);
  NoiseCanceller volts(config), microvolts(config);
  double max_diff = 0.0, sum_sq = 0.0;
  for (std::size_t i = 0; i < rec.inner.size(); ++i) {
    const auto a = volts.process(rec.inner[i], rec.outer[i]);
    const double a_dnf = a[NoiseCanceller::kDnf], a_nlms = col(volts, a, "nlms");
    const auto b = microvolts.process(rec.inner[i] * 1e6, rec.outer[i] * 1e6);
    const double b_dnf = b[NoiseCanceller::kDnf], b_nlms = col(microvolts, b, "nlms");
    max_diff = std::max({max_diff, std::abs(a_dnf * 1e6 - b_dnf), std::abs(a_nlms * 1e6 - b_nlms)});
    sum_sq += b_dnf * b_dnf;
  }
  const double rms = std::sqrt(sum_sq / static_cast<double>(rec.inner.size()));
  EXPECT_LT(max_diff, 1e-9 * rms);
  EXPECT_GT(volts.dnf().weight_distance(0), 0.0);  // it did learn
}

// Improvement 4: exceeding the bound resets the net and passes the delayed
// signal through for that sample.
TEST(DeepNeuronalFilter, DivergenceResetsTheNetAndPassesTheSignal) {
  DeepNeuronalFilter f({.taps = 10, .learning_rate = 0.5, .normalise = false, .zero_output_weights = false,
                        .divergence_bound = 1e-6});
  const auto s = test::splitmix64_uniform(7, 500);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double out = f.filter(s[i], s[i]);
    ASSERT_EQ(out, f.delayed_signal());
    ASSERT_EQ(f.remover(), 0.0);
  }
  EXPECT_GT(f.divergence_events(), 400u);
  EXPECT_EQ(f.network().weight_distance(0), 0.0);
}

TEST(DeepNeuronalFilter, NonFiniteInputIsCountedAndForgotten) {
  DeepNeuronalFilter f({.taps = 10}), fresh({.taps = 10});
  const auto s = test::splitmix64_uniform(8, 400);
  EXPECT_TRUE(std::isnan(f.filter(std::nan(""), 0.1)));
  EXPECT_EQ(f.nonfinite_events(), 1u);
  // Weights are untouched by the NaN, state is fresh: same as a new filter.
  for (double v : s) ASSERT_EQ(f.filter(v, v), fresh.filter(v, v));
}

TEST(DeepNeuronalFilter, SaveAndResume) {
  const auto s = test::splitmix64_uniform(9, 2000);
  DeepNeuronalFilter f({.taps = 12, .seed = 4});
  for (double v : s) f.filter(v, v);
  std::stringstream file;
  f.save(file);
  auto g = DeepNeuronalFilter::load(file);
  EXPECT_EQ(g.config().taps, 12u);
  EXPECT_EQ(g.network().weight_distance(0), f.network().weight_distance(0));
  f.reset();
  for (double v : s) ASSERT_EQ(f.filter(v, 0.5 * v), g.filter(v, 0.5 * v));
}

// DnfConfig's comparison and the text format come from one table: a change
// of any field makes another config, is written, and reads back; a file of
// an older version reads with the fields it predates at their defaults.
TEST(DnfFields, EveryFieldIsComparedSavedAndLoaded) {
  const DnfConfig base{.taps = 12, .seed = 4};
  std::size_t changed_fields = 0;
  for (const auto& field : dnf_fields()) {
    SCOPED_TRACE(std::string(field.name));
    DnfConfig other = base;
    const auto now = field.get(base);
    // A valid other value of each kind.
    if (const auto* u = std::get_if<std::uint64_t>(&now)) {
      field.set(other, SettingValue(*u + 1));
    } else if (const auto* d = std::get_if<double>(&now)) {
      field.set(other, SettingValue(*d == 0.0 ? 0.25 : *d * 1.5));
    } else if (const auto* b = std::get_if<bool>(&now)) {
      field.set(other, SettingValue(!*b));
    } else {
      field.set(other, SettingValue(std::get<std::string>(now) == "relu" ? std::string("tanh") : std::string("relu")));
    }
    other.validate();
    EXPECT_FALSE(other == base);
    EXPECT_TRUE(other == other);
    std::stringstream file;
    DeepNeuronalFilter(other).save(file);
    EXPECT_NE(file.str().find("\n" + std::string(field.name) + " "), std::string::npos);
    const auto loaded = DeepNeuronalFilter::load(file);
    EXPECT_TRUE(loaded.config() == other);
    EXPECT_EQ(field.get(loaded.config()), field.get(other));
    ++changed_fields;
  }
  EXPECT_EQ(changed_fields, dnf_fields().size());
  // An unset delay is taps / 2: equal to one set to it.
  DnfConfig set_delay = base;
  set_delay.signal_delay = base.taps / 2;
  EXPECT_TRUE(set_delay == base);

  // Version 1 predates the burst weighting and the linear path.
  DnfConfig newer = base;
  newer.burst_exponent = 2.0;
  newer.linear_rate = 0.5;
  newer.linear_feeds_net = false;  // a version-1 net sees the taps only
  std::stringstream v2;
  DeepNeuronalFilter(newer).save(v2);
  std::string v1;
  for (std::string line; std::getline(v2, line);) {
    const auto key = line.substr(0, line.find(' '));
    if (key == "dnfkit-dnf") line = "dnfkit-dnf 1";
    const bool since_2 = std::any_of(dnf_fields().begin(), dnf_fields().end(),
                                     [&](const DnfField& f) { return f.since >= 2 && f.name == key; });
    if (!since_2 && key != "linear") v1 += line + "\n";
  }
  std::stringstream old_file(v1);
  const auto old = DeepNeuronalFilter::load(old_file);
  EXPECT_EQ(old.config().burst_exponent, DnfConfig{}.burst_exponent);
  EXPECT_EQ(old.config().linear_rate, DnfConfig{}.linear_rate);
  EXPECT_EQ(old.config().taps, base.taps);
}

// Version 4: the linear stage and a net that sees its prediction (one input
// more) save and load as they are; a version-3 file's net does not see it.
TEST(DnfFile, LinearStageRoundTripsInVersionFour) {
  DnfConfig c;
  c.taps = 10;
  c.linear_rate = 0.05;
  DeepNeuronalFilter a(c);
  for (int i = 0; i < 2000; ++i) a.filter(std::sin(0.3 * i) + 0.5 * std::cos(1.1 * i), std::cos(1.1 * i));
  std::stringstream file;
  a.save(file);
  EXPECT_EQ(file.str().rfind("dnfkit-dnf 4\n", 0), 0u);
  EXPECT_EQ(a.network().inputs(), 16u);  // 10 taps and the stage's prediction, padded to a multiple of 8
  auto b = DeepNeuronalFilter::load(file);
  EXPECT_EQ(b.config(), a.config());
  EXPECT_EQ(b.linear_weights(), a.linear_weights());
  std::stringstream again;
  b.save(again);
  EXPECT_EQ(again.str(), file.str());
}

// On a short simulated recording the DNF's output is closer to the clean
// signal than the unfiltered inner electrode by a clear margin.
TEST(NoiseCanceller, BeatsTheUnfilteredSignalOnASimulation) {
  const auto rec = datasets::simulate({.seconds = 60.0, .seed = 11});
  const auto config = CancellerConfig::defaults_for(rec.fs);
  NoiseCanceller chain(config);
  std::vector<double> inner, dnf;
  for (std::size_t i = 0; i < rec.inner.size(); ++i) {
    const auto out = chain.process(rec.inner[i], rec.outer[i], rec.trigger[i]);
    inner.push_back(out[NoiseCanceller::kSignal]);
    dnf.push_back(out[NoiseCanceller::kDnf]);
  }
  const auto clean = clean_as_output(rec.clean, config);
  const std::size_t half = rec.inner.size() / 2;  // after convergence
  const auto tail = [&](const std::vector<double>& v) { return std::span<const double>(v).subspan(half); };
  const double snr_inner = dsp::snr_db(tail(inner), tail(clean));
  const double snr_dnf = dsp::snr_db(tail(dnf), tail(clean));
  EXPECT_GT(snr_dnf, snr_inner + 3.0) << "inner " << snr_inner << " dB, DNF " << snr_dnf << " dB";
  EXPECT_EQ(chain.dnf().divergence_events(), 0u);
}

TEST(NoiseCanceller, TriggerAndColumnsAreAlignedWithTheOutput) {
  auto config = CancellerConfig::defaults_for(250.0);
  config.prefilter.enabled = false;
  config.dnf.learning_rate = 0.0;
  NoiseCanceller chain(config);
  const std::size_t d = chain.delay();
  for (std::size_t n = 0; n < 300; ++n) {
    const auto out = chain.process(static_cast<double>(n), 0.5 * static_cast<double>(n), n == 100 ? 1.0 : 0.0);
    const double expected = n >= d ? static_cast<double>(n - d) : 0.0;
    ASSERT_EQ(out[NoiseCanceller::kSignal], expected);
    ASSERT_EQ(col(chain, out, "laplace"), expected - 0.5 * expected);
    ASSERT_EQ(out[chain.trigger_index()], n == 100 + d ? 1.0 : 0.0);
  }
}

// The DNF removes mains from a real ECG, the reference being a 50 Hz sine
// in step with the samples: at least 30 dB less power at 50 Hz once learned.
TEST(DeepNeuronalFilter, RemovesMainsFromRealEcg) {
  const auto datasets = test::shared_datasets();
  if (!datasets) GTEST_SKIP() << "../shared/datasets not found: mains removal on real ECG not checked";
  const auto adc = test::read_column(*datasets / "ecg-mains" / "ecg50hz.dat", 0);
  ASSERT_GT(adc.size(), 10000u);  // 10 s
  const double fs = 1000.0;
  DeepNeuronalFilter f({.taps = 20, .layers = 3, .learning_rate = 0.025});
  std::vector<double> in, out;
  for (std::size_t n = 0; n < adc.size(); ++n) {
    const double ref = std::sin(2 * std::numbers::pi * 50.0 * static_cast<double>(n) / fs);
    out.push_back(f.filter(adc[n] - 2048.0, ref));
    in.push_back(f.delayed_signal());
  }
  const std::size_t start = adc.size() / 2;  // the last 5 s, after convergence
  dsp::Welch welch({.fs = fs, .nperseg = 1000});
  const auto before = welch.estimate(std::span<const double>(in).subspan(start));
  const auto after = welch.estimate(std::span<const double>(out).subspan(start));
  const double drop_db = 10 * std::log10(dsp::band_power(before, 50.0, 50.0) / dsp::band_power(after, 50.0, 50.0));
  EXPECT_GT(drop_db, 30.0);
}

TEST(CancellerBank, ChannelsWithOwnSettingsOrSharedReferencesAndATrigger) {
  const auto config = CancellerConfig::defaults_for(250.0);
  auto other = config;
  other.dnf.taps = 30;
  other.dnf.warmup = other.default_warmup();
  const auto a = test::splitmix64_uniform(20, 1000), b = test::splitmix64_uniform(21, 1000);
  CancellerBank bank({channel(0, 2, config), channel(1, 2, other)}, 4, 3);
  NoiseCanceller alone(config), alone_other(other);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double trigger = i % 100 == 0 ? 1.0 : 0.0;
    const std::vector<double> frame{a[i], b[i], 0.5 * a[i], trigger};
    const auto out = bank.process(frame);
    ASSERT_EQ(out.size(), 2u);
    const auto want = alone.process(a[i], 0.5 * a[i], trigger);
    // Whole rows: the DNF, the baselines, the trigger delayed by chain 0's D.
    ASSERT_TRUE(std::equal(out[0].begin(), out[0].end(), want.begin(), want.end()));
    ASSERT_EQ(out[1][NoiseCanceller::kDnf], alone_other.process(b[i], 0.5 * a[i], trigger)[NoiseCanceller::kDnf]);
  }
  EXPECT_EQ(bank.delay(1), 15u);
  EXPECT_THROW(CancellerBank({channel(0, 3, config)}, 3), std::invalid_argument);
  EXPECT_THROW(CancellerBank({channel(0, 1, config)}, 3, 3), std::invalid_argument);  // trigger outside the frame
  auto two = channel(0, 1, config);
  two.route.references = {1, 2};
  EXPECT_THROW(CancellerBank({two}, 3), std::invalid_argument);  // 2 references to a chain of 1
  EXPECT_THROW(CancellerBank({}, 3), std::invalid_argument);
  EXPECT_THROW(bank.process(std::vector<double>(3, 0.0)), std::invalid_argument);
}

// Baselines cost only where they are used, and turning them off changes
// nothing else: the DNF's output is the same bit for bit.
TEST(NoiseCanceller, BaselinesAreOptionalAndIndependentOfTheDnf) {
  const auto rec = datasets::simulate({.seconds = 20.0, .seed = 14});
  auto config = CancellerConfig::defaults_for(rec.fs);
  auto bare = config;
  bare.baselines = dnf::no_baselines();
  NoiseCanceller full(config), lean(bare);
  bool lms_moved = false;
  for (std::size_t i = 0; i < rec.inner.size(); ++i) {
    const auto f = full.process(rec.inner[i], rec.outer[i]);
    const double f_dnf = f[NoiseCanceller::kDnf], f_lms = col(full, f, "lms"), f_signal = f[NoiseCanceller::kSignal];
    const auto l = lean.process(rec.inner[i], rec.outer[i]);
    ASSERT_EQ(f_dnf, l[NoiseCanceller::kDnf]) << "sample " << i;
    lms_moved = lms_moved || f_lms != f_signal;
  }
  EXPECT_TRUE(lms_moved);
  EXPECT_EQ(lean.columns(), (std::vector<std::string>{"signal", "dnf", "remover", "trigger", "reference"}));
  EXPECT_EQ(full.columns(),
            (std::vector<std::string>{"signal", "dnf", "remover", "lms", "nlms", "laplace", "trigger", "reference"}));
}

// The warm-up waits for the slowest configured high-pass to settle, not for
// a hard-coded 0.5 Hz one, and is just the taps without pre-filters.
TEST(CancellerConfig, WarmupFollowsTheConfiguredHighPass) {
  auto c = CancellerConfig::defaults_for(250.0);
  EXPECT_EQ(c.dnf.warmup, 1500u + 50u);  // 3 fs / 0.5 + taps
  c.prefilter.signal_highpass = 1.0;
  EXPECT_EQ(c.default_warmup(), 750u + 50u);
  c.prefilter.reference_highpass = 0.25;  // now the slowest
  EXPECT_EQ(c.default_warmup(), 3000u + 50u);
  c.prefilter.enabled = false;
  EXPECT_EQ(c.default_warmup(), 50u);
}

// A mains band-stop beyond Nyquist is refused with the settings, before a
// chain is built from them.
TEST(CancellerConfig, MainsBandStopMustLieBelowNyquist) {
  auto c = CancellerConfig::defaults_for(100.0);
  EXPECT_EQ(c.prefilter.mains, 0.0) << "by default no band-stop where it cannot be placed";
  EXPECT_EQ(CancellerConfig::defaults_for(125.0).prefilter.mains, 50.0);
  c.prefilter.mains = 50.0;  // 50 Hz +- 1.25 reaches past 50 Hz
  try {
    c.validate();
    FAIL() << "a 50 Hz band-stop at fs 100 Hz was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mains band-stop 50 +- 1.25 Hz must lie between 0 and fs/2 = 50 Hz"),
              std::string::npos)
        << e.what();
  }
  c.prefilter.mains = 0.0;
  EXPECT_NO_THROW(c.validate());
  EXPECT_NO_THROW(CancellerConfig::defaults_for(125.0).validate());  // 51.25 < 62.5
}

TEST(NoiseCanceller, NonFiniteSamplesDoNotPoisonTheChain) {
  const auto rec = datasets::simulate({.seconds = 20.0, .seed = 12});
  const auto config = CancellerConfig::defaults_for(rec.fs);
  NoiseCanceller chain(config);
  std::size_t nan_outputs = 0;
  for (std::size_t i = 0; i < rec.inner.size(); ++i) {
    const double s = (i == 3000 || i == 3001) ? std::nan("") : rec.inner[i];
    const double r = i == 4000 ? std::numeric_limits<double>::infinity() : rec.outer[i];
    const auto out = chain.process(s, r, rec.trigger[i]);
    const bool finite = std::isfinite(out[NoiseCanceller::kDnf]) && std::isfinite(col(chain, out, "lms")) &&
                        std::isfinite(col(chain, out, "nlms"));
    if (!finite) ++nan_outputs;
    if (i > 4500) {
      ASSERT_TRUE(finite) << "sample " << i;
    }
  }
  EXPECT_EQ(chain.nonfinite_events(), 3u);  // the pre-filters saw three bad samples
  EXPECT_LE(nan_outputs, 3u);
}

// The float net follows the double one: on a simulation its SNR is within
// 0.5 dB (float rounding, ~1e-7 relative, perturbs the learning path but
// not where it converges).
TEST(DeepNeuronalFilterFloat, CleansLikeTheDoubleFilter) {
  const auto rec = datasets::simulate({.seconds = 60.0, .seed = 13});
  auto config = CancellerConfig::defaults_for(rec.fs);
  config.prefilter.enabled = false;
  DeepNeuronalFilter d(config.dnf);
  DeepNeuronalFilterFloat f(config.dnf);
  std::vector<double> out_d, out_f, clean;
  for (std::size_t i = 0; i < rec.inner.size(); ++i) {
    out_d.push_back(d.filter(rec.inner[i], rec.outer[i]));
    out_f.push_back(f.filter(rec.inner[i], rec.outer[i]));
    clean.push_back(i >= d.delay() ? rec.clean[i - d.delay()] : 0.0);
  }
  const std::size_t half = rec.inner.size() / 2;
  const auto tail = [&](const std::vector<double>& v) { return std::span<const double>(v).subspan(half); };
  const double snr_d = dsp::snr_db(tail(out_d), tail(clean)), snr_f = dsp::snr_db(tail(out_f), tail(clean));
  EXPECT_NEAR(snr_f, snr_d, 0.5);
  EXPECT_GT(snr_d, dsp::snr_db(tail(rec.inner), tail(clean)) + 3.0);
  std::stringstream file;
  f.save(file);
  EXPECT_EQ(DeepNeuronalFilterFloat::load(file).network().weight_distance(0), f.network().weight_distance(0));
}

// Chains shared out over threads: every frame's results equal those of one
// thread bit for bit (each chain sees its samples in order), through
// processing, bridged gaps and restarts; the groups are contiguous, cover
// every chain and balance the nets' cost.
TEST(CancellerBank, ThreadsGiveTheResultsOfOneThread) {
  auto small = CancellerConfig::defaults_for(250.0);
  small.dnf.taps = 20;
  small.dnf.warmup = small.default_warmup();
  const auto big = CancellerConfig::defaults_for(250.0);  // 50 taps: about 6x the work of 20
  std::vector<BankChannel> channels;
  for (std::size_t c = 0; c < 7; ++c) channels.push_back(channel(c % 2, 2, c < 2 ? big : small));
  const auto a = test::splitmix64_uniform(30, 1500), b = test::splitmix64_uniform(31, 1500);
  CancellerBank one(channels, 3), three(channels, 3, std::nullopt, 3);
  ASSERT_EQ(one.threads(), 1u);
  ASSERT_EQ(three.threads(), 3u);
  EXPECT_EQ(three.first(0), 0u);
  EXPECT_EQ(three.first(3), 7u);
  for (std::size_t g = 0; g < 3; ++g) EXPECT_LT(three.first(g), three.first(g + 1)) << "group " << g << " is empty";
  EXPECT_EQ(three.first(1), 1u) << "the first 50-tap chain costs about a third of the bank";
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (i == 700) {
      one.restart();
      three.restart();
    }
    const std::vector<double> frame{a[i], b[i], 0.3 * a[i] + 0.2 * b[i]};
    const bool gap = i % 97 == 5;
    const auto x = gap ? one.bridge() : one.process(frame);
    const auto y = gap ? three.bridge() : three.process(frame);
    for (std::size_t c = 0; c < channels.size(); ++c) {
      ASSERT_TRUE(std::equal(x[c].begin(), x[c].end(), y[c].begin(), y[c].end())) << "sample " << i << " chain " << c;
    }
  }
  // A chain in float is a float chain's, bit for bit.
  CancellerBank mixed({channel(0, 2, small), channel(1, 2, small, true)}, 3, std::nullopt, 2);
  NoiseCanceller alone_double(small), alone_float(small, true);
  for (std::size_t i = 0; i < 500; ++i) {
    const std::vector<double> frame{a[i], b[i], 0.3 * a[i] + 0.2 * b[i]};
    const auto out = mixed.process(frame);
    ASSERT_EQ(out[0][NoiseCanceller::kDnf], alone_double.process(a[i], frame[2])[NoiseCanceller::kDnf]);
    ASSERT_EQ(out[1][NoiseCanceller::kDnf], alone_float.process(b[i], frame[2])[NoiseCanceller::kDnf]);
  }
  EXPECT_TRUE(mixed.chain(1).single_precision());
  // More threads than chains: one per chain.
  EXPECT_EQ(CancellerBank({channel(0, 1, small)}, 2, std::nullopt, 4).threads(), 1u);
}

// threads = 0: one thread per kCostPerThread of work, within [1, hardware].
TEST(CancellerBank, AutomaticThreadsFollowTheWork) {
  constexpr double unit = CancellerBank::kCostPerThread;
  EXPECT_EQ(CancellerBank::automatic_threads(0.0, 8), 1u);
  EXPECT_EQ(CancellerBank::automatic_threads(0.99 * unit, 8), 1u);
  EXPECT_EQ(CancellerBank::automatic_threads(2.5 * unit, 8), 2u);
  EXPECT_EQ(CancellerBank::automatic_threads(100 * unit, 8), 8u);
  EXPECT_EQ(CancellerBank::automatic_threads(100 * unit, 0), 1u) << "an unknown core count";
  // Seven small chains are far less than one thread's work.
  auto small = CancellerConfig::defaults_for(250.0);
  small.dnf.taps = 20;
  std::vector<BankChannel> channels;
  for (std::size_t c = 0; c < 7; ++c) channels.push_back(channel(c % 2, 2, small));
  EXPECT_EQ(CancellerBank(channels, 3, std::nullopt, 0).threads(), 1u);
}

// The pool runs every part once per job, part 0 on the caller, and passes
// a part's exception to the caller without losing the pool.
TEST(WorkerPool, RunsEveryPartOnceAndRethrows) {
  WorkerPool pool(3);
  ASSERT_EQ(pool.size(), 3u);
  std::vector<int> runs(3, 0);
  const auto caller = std::this_thread::get_id();
  bool part0_on_caller = false;
  auto job = [&](std::size_t part) {
    ++runs[part];
    if (part == 0) part0_on_caller = std::this_thread::get_id() == caller;
  };
  for (int k = 0; k < 1000; ++k) pool.run(job);
  EXPECT_EQ(runs, (std::vector<int>{1000, 1000, 1000}));
  EXPECT_TRUE(part0_on_caller);
  auto failing = [](std::size_t part) {
    if (part == 2) throw std::runtime_error("part 2 failed");
  };
  EXPECT_THROW(pool.run(failing), std::runtime_error);
  pool.run(job);  // still usable
  EXPECT_EQ(runs[2], 1001);
}
