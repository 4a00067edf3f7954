// Issues 10 and 23: adaptation mode control, the linear path, and the
// do-no-harm guard and monitor, on simulations whose truth is known.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/dsp/zero_phase.hpp"

namespace {

using namespace dnfkit;

// Uniform noise in [-0.5, 0.5) from a small LCG: deterministic, and the same
// everywhere (no <random> distribution differences).
struct UniformNoise {
  std::uint64_t state;
  double operator()() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
  }
};

// The ring simulation (seed 3, 120 s) with its noise scaled, in both
// electrodes, to an input SNR in 1-40 Hz (as the benchmark families do).
struct Mix {
  std::vector<double> inner, outer, clean;
};
Mix ring_at(double snr_db) {
  const auto sim = datasets::simulate({.seconds = 120.0, .seed = 3});
  const auto band = dsp::butterworth_bandpass(2, sim.fs, 1.0, 40.0);
  const auto power = [&](const std::vector<double>& x) {
    const auto y = dsp::sosfiltfilt(band, x);
    double p = 0;
    for (const double v : y) p += v * v;
    return p;
  };
  const double k = std::sqrt(power(sim.clean) / power(sim.noise) * std::pow(10.0, -snr_db / 10.0));
  Mix m;
  for (std::size_t i = 0; i < sim.inner.size(); ++i) {
    const double ring_noise = sim.outer[i] - 0.1 * sim.clean[i];  // the default crosstalk is 0.1
    m.inner.push_back(sim.clean[i] + k * sim.noise[i]);
    m.outer.push_back(0.1 * sim.clean[i] + k * ring_noise);
    m.clean.push_back(sim.clean[i]);
  }
  return m;
}

struct Run {
  double change_db = 0;  // truth: SI-SNR change over the inner channel, 1-40 Hz, last 60 s
  dnf::GuardReading reading;
};

double si_snr_db(const std::vector<double>& out, const std::vector<double>& truth, std::size_t from) {
  const auto band = dsp::butterworth_bandpass(2, 250.0, 1.0, 40.0);
  const auto y = dsp::sosfiltfilt(band, out), c = dsp::sosfiltfilt(band, truth);
  return dsp::scale_invariant_snr_db(std::span<const double>(y).subspan(from), std::span<const double>(c).subspan(from));
}

Run clean_mix(const Mix& m, dnf::CancellerConfig config) {
  dnf::NoiseCanceller chain(config);
  std::vector<double> out, in;
  for (std::size_t i = 0; i < m.inner.size(); ++i) {
    const auto s = chain.process(m.inner[i], m.outer[i]);
    out.push_back(s[dnf::NoiseCanceller::kDnf]);
    in.push_back(s[dnf::NoiseCanceller::kSignal]);
  }
  const auto truth = dnf::clean_as_output(m.clean, config);
  const std::size_t from = out.size() - static_cast<std::size_t>(60 * 250.0);
  EXPECT_TRUE(chain.guard().has_value());
  return {si_snr_db(out, truth, from) - si_snr_db(in, truth, from), chain.guard()->overall()};
}

// A chain that harms a quiet recording: a fast linear path, no mode
// control (its misadjustment and the trace of the signal in the ring
// outweigh the little noise there is).
dnf::CancellerConfig harmful_chain(bool guarded) {
  auto c = dnf::CancellerConfig::defaults_for(250.0);
  c.dnf.burst_exponent = 0.0;
  c.dnf.linear_rate = 0.1;
  c.baselines = dnf::no_baselines();
  c.guard.enabled = guarded;
  return c;
}

TEST(SignalGuard, DoesNothingWhenThereIsNothingToDo) {
  const auto quiet = ring_at(20.0);
  const auto unguarded = clean_mix(quiet, harmful_chain(false));
  const auto guarded = clean_mix(quiet, harmful_chain(true));
  std::printf("+20 dB: unguarded %+.2f dB (applied %.2f, SNR %.1f dB, loss %.2f dB, added %.3f); guarded %+.2f dB "
              "(applied %.2f)\n",
              unguarded.change_db, unguarded.reading.applied, unguarded.reading.snr_db, unguarded.reading.loss_db,
              unguarded.reading.added, guarded.change_db, guarded.reading.applied);
  // The truth first: this chain does harm the quiet recording ...
  EXPECT_LT(unguarded.change_db, -0.5);
  // ... which the monitor sees on the unguarded output, and the guard prevents.
  EXPECT_TRUE(unguarded.reading.harm());
  EXPECT_GT(unguarded.reading.snr_db, 11.0);  // quiet by the guard's own estimate
  EXPECT_GE(guarded.change_db, -0.5);
  EXPECT_LT(guarded.reading.applied, 0.2);
  EXPECT_FALSE(guarded.reading.harm());
}

TEST(SignalGuard, AppliesTheRemoverWhereTheNoiseIs) {
  const auto noisy = ring_at(-5.0);
  const auto unguarded = clean_mix(noisy, harmful_chain(false));
  const auto guarded = clean_mix(noisy, harmful_chain(true));
  std::printf("-5 dB: unguarded %+.2f dB, guarded %+.2f dB (applied %.2f, SNR %.1f dB)\n", unguarded.change_db,
              guarded.change_db, guarded.reading.applied, guarded.reading.snr_db);
  EXPECT_GT(guarded.reading.applied, 0.95);
  EXPECT_GT(guarded.change_db, 5.0);
  // Whatever the guard holds back in a noisy recording costs little.
  EXPECT_GT(guarded.change_db, unguarded.change_db - 0.5);
  EXPECT_FALSE(guarded.reading.harm());
}

// Off, the guard only watches: the output is the DNF's own, bit for bit.
TEST(SignalGuard, OffItOnlyWatches) {
  const auto m = ring_at(0.0);
  auto config = dnf::CancellerConfig::defaults_for(250.0);
  config.guard.enabled = false;
  dnf::NoiseCanceller chain(config);
  for (std::size_t i = 0; i < 20000; ++i) {
    const auto s = chain.process(m.inner[i], m.outer[i]);
    ASSERT_EQ(s[dnf::NoiseCanceller::kDnf], chain.dnf().error()) << "sample " << i;
  }
  EXPECT_EQ(chain.guard()->overall().applied, 1.0);
  EXPECT_GT(chain.guard()->counted(), 10000u);
}

TEST(SignalGuard, RejectsImpossibleSettings) {
  dnf::GuardConfig g;
  g.quiet_db = g.noisy_db;
  EXPECT_THROW(g.validate(), std::invalid_argument);
  g = {};
  g.noise_share = 0.0;
  EXPECT_THROW(g.validate(), std::invalid_argument);
  g = {};
  g.time_constant = 0.5;
  EXPECT_THROW(dnf::SignalGuard(g, 250.0, 40.0), std::invalid_argument);
  g = {};
  g.gate_low = -1.0;
  EXPECT_THROW(g.validate(), std::invalid_argument);
  auto chain = dnf::CancellerConfig::defaults_for(250.0);
  chain.guard.gate_low = 40.0;  // the gate's band would be empty below the 40 Hz reference high-pass
  EXPECT_THROW(chain.validate(), std::invalid_argument);
}

// The gate's band (gate_low): a recording whose power is a slow wave (eye
// movements at 1 Hz) with muscle noise at 20 Hz and above looks quiet to a
// gate counting the whole band below f_r (estimated SNR about 21 dB, so it
// applies nothing), and noisy to one counting from 4 Hz up, where the slow
// wave keeps 1/256 of its power (so it applies the whole remover).
TEST(SignalGuard, TheGatesBandLeavesOutTheSlowWaves) {
  const double fs = 250.0, pi = 3.14159265358979;
  dsp::BiquadCascade<double> muscle_band(dsp::butterworth_highpass(4, fs, 20.0));
  double applied[2] = {};
  for (const double gate_low : {0.0, 4.0}) {
    UniformNoise noise{5};
    muscle_band.reset();
    dnf::SignalGuard guard({.time_constant = 2.0 * fs, .gate_low = gate_low}, fs, 40.0);
    for (int i = 0; i < 60 * 250; ++i) {
      const double muscle = std::sqrt(12.0) * muscle_band.filter(noise());  // power about 0.7
      const double d = 10.0 * std::sin(2 * pi * 1.0 * i / fs) + muscle;
      (void)guard.apply(d, muscle, true, true);
    }
    applied[gate_low > 0.0] = guard.recent().applied;  // the mean fraction over the last 2 s
  }
  EXPECT_LT(applied[0], 0.1);
  EXPECT_GT(applied[1], 0.9);
}

// matched_removal: a quiet recording (a 10 Hz wave of power 50 over white
// noise of power 1/12, estimated SNR about 25 dB), which the SNR gate leaves
// alone. A remover that is the noise itself: C = P = <n_L^2>, N = 0.5 <n_H^2>
// (n_H = n - n_L, so N / P is 1.56 for white noise), and the largest
// fraction is the root of 2a - a^2 = m N / P. A remover that also holds a
// trace of the signal (0.3 of it) takes out far more than the noise, so it
// is held back to a tenth of that, and the wave is kept.
TEST(SignalGuard, TheMatchedRemovalAppliesWhatTheEvidenceAllows) {
  const double fs = 250.0, pi = 3.14159265358979;
  struct Result {
    double applied, kept, expected;
  };
  const auto run = [&](double matched, double trace) {
    UniformNoise noise{11};
    dnf::SignalGuard guard({.time_constant = 5.0 * fs, .matched_removal = matched}, fs, 40.0);
    dsp::BiquadCascade<double> noise_low(dsp::butterworth_lowpass(2, fs, 40.0));
    double wave_out = 0.0, wave_in = 0.0, low = 0.0, high = 0.0;
    for (int i = 0; i < 60 * 250; ++i) {
      const double wave = 10.0 * std::sin(2 * pi * 10.0 * i / fs), n = noise();
      const double out = guard.apply(wave + n, n + trace * wave, true, true);
      const double n_low = noise_low.filter(n);
      if (i >= 30 * 250) {
        wave_out += (out - n) * wave;  // the wave's share of the output, by its correlation
        wave_in += wave * wave;
        low += n_low * n_low;
        high += (n - n_low) * (n - n_low);
      }
    }
    const double m_n_over_p = matched * 0.5 * high / low;
    return Result{guard.recent().applied, wave_out / wave_in, 1.0 - std::sqrt(1.0 - m_n_over_p)};
  };
  const auto off = run(0.0, 0.0), noise_only = run(0.5, 0.0), traced = run(0.5, 0.3);
  std::printf("applied: off %.3f, the noise %.3f, with a trace %.4f (kept %.4f)\n", off.applied, noise_only.applied,
              traced.applied, traced.kept);
  EXPECT_LT(off.applied, 0.01);
  // The guard's averages run over the last 5 s, the expectation over 30 s.
  EXPECT_NEAR(noise_only.applied, noise_only.expected, 0.05);
  EXPECT_LT(traced.applied, 0.1 * noise_only.applied);
  EXPECT_GT(traced.kept, 0.99);
  // Above 1 the remover would take out more than the noise there.
  dnf::GuardConfig g;
  g.matched_removal = 1.5;
  EXPECT_THROW(g.validate(), std::invalid_argument);
  g.matched_removal = -0.1;
  EXPECT_THROW(g.validate(), std::invalid_argument);
  g.matched_removal = std::nan("");
  EXPECT_THROW(g.validate(), std::invalid_argument);
}

// Adaptation mode control: with a steady reference every weight is 1 (q
// equals its mean); a burst raises the weight, a quiet stretch lowers it.
TEST(AdaptationModeControl, WeighsLoudStretchesOverQuietOnes) {
  dnf::DnfConfig c;
  c.taps = 10;
  c.burst_exponent = 3.0;
  c.burst_time_constant = 50.0;
  c.power_time_constant = 2000.0;
  dnf::DeepNeuronalFilter f(c);
  double steady = 0;
  for (int i = 0; i < 4000; ++i) {
    f.filter(0.0, std::sin(0.7 * i));
    steady = f.adaptation_weight();
  }
  EXPECT_NEAR(steady, 1.0, 0.15);
  double loud = 0;
  for (int i = 0; i < 100; ++i) {
    f.filter(0.0, 4.0 * std::sin(0.7 * i));
    loud = f.adaptation_weight();
  }
  EXPECT_GT(loud, 2.0);
  EXPECT_LE(loud, c.burst_weight_max);
  double quiet = 0;
  for (int i = 0; i < 300; ++i) {
    f.filter(0.0, 0.2 * std::sin(0.7 * i));
    quiet = f.adaptation_weight();
  }
  EXPECT_LT(quiet, 0.5);
  c.burst_exponent = -1.0;
  EXPECT_THROW(dnf::DeepNeuronalFilter{c}, std::invalid_argument);
}

// With the net's rate near zero (0 would turn learning off altogether), the
// linear path alone must cancel a scaled copy of the reference, as NLMS does.
TEST(LinearPath, CancelsAScaledReferenceAsNlmsDoes) {
  dnf::DnfConfig c;
  c.taps = 8;
  c.signal_delay = 0;
  c.learning_rate = 1e-9;
  c.linear_rate = 0.2;
  c.normalise = true;
  c.power_time_constant = 500.0;
  dnf::DeepNeuronalFilter f(c);
  double residual = 0, input = 0;
  for (int i = 0; i < 20000; ++i) {
    const double r = std::sin(0.31 * i) + 0.3 * std::sin(1.7 * i);
    const double e = f.filter(-2.5 * r, r);
    if (i >= 15000) {
      residual += e * e;
      input += 6.25 * r * r;
    }
  }
  EXPECT_LT(residual / input, 1e-4);
  ASSERT_EQ(f.linear_weights().size(), 8u);
}

// The file keeps the stages' settings and weights (version 4 with the
// linear stage, 5 with the Wiener stage too); the running state is the
// archive's (Chains/RunningState, whose defaults have both stages).
TEST(LinearPath, SaveAndLoadKeepTheStagesWeights) {
  for (const bool wiener : {false, true}) {
    dnf::DnfConfig c;
    c.taps = 12;
    c.linear_rate = 0.05;
    c.burst_exponent = 2.0;
    c.burst_time_constant = 40.0;
    c.power_time_constant = 400.0;
    c.wiener_rate = wiener ? 0.05 : 0.0;
    c.wiener_highpass = wiener ? 0.1 : 0.0;
    dnf::DeepNeuronalFilter a(c);
    for (int i = 0; i < 3000; ++i) a.filter(std::tanh(2 * std::cos(0.9 * i)) + 0.1 * std::sin(0.05 * i), std::cos(0.9 * i));
    std::stringstream file;
    a.save(file);
    EXPECT_EQ(file.str().rfind(wiener ? "dnfkit-dnf 5" : "dnfkit-dnf 4", 0), 0u) << file.str().substr(0, 20);
    auto b = dnf::DeepNeuronalFilter::load(file);
    EXPECT_EQ(b.config(), a.config());
    EXPECT_EQ(b.linear_weights(), a.linear_weights());
    EXPECT_EQ(b.wiener_weights(), a.wiener_weights());
    EXPECT_NE(a.linear_weights()[0], 0.0);
    EXPECT_EQ(a.wiener_weights()[0] != 0.0, wiener);
  }
}

}  // namespace

namespace {

// The burst weight (up to 20) times the linear path's step must not make
// NLMS unstable: the path's step is capped at half the error.
TEST(LinearPath, BurstWeightNeverMakesItUnstable) {
  dnf::DnfConfig c;
  c.taps = 16;
  c.linear_rate = 0.9;  // any weight above 2.2 would take NLMS past its limit of 2
  c.burst_exponent = 3.0;
  c.burst_time_constant = 50.0;
  c.power_time_constant = 1000.0;
  dnf::DeepNeuronalFilter f(c);
  UniformNoise noise{12345};
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    // Moderate, rare bursts: q / mean(q) is large while the power ratio
    // that divides it is not, so the weight comes near its limit of 20.
    const double gain = (i / 500) % 10 == 9 ? 1.6 : 1.0;
    const double r = gain * noise();
    const double e = f.filter(2.0 * r + 0.01 * noise(), r);
    if (i > 10000) worst = std::max(worst, std::abs(e));
  }
  EXPECT_EQ(f.divergence_events(), 0u);
  EXPECT_LT(worst, 0.5);  // the signal reaches +-1.6; cancelled, far less
}

}  // namespace

namespace {

// Issue 34: the DNF's linear stage is the NLMS column: with the net kept
// still (a rate of 1e-12 from zero output weights moves its output by
// about that much) and no guard, the DNF column follows the NLMS column.
// Not to rounding: the DNF scales a window by the reference's running RMS
// at its newest sample, NLMS each sample by the RMS at its own time; with
// a 10 s time constant over a 0.2 s window that differs by well under 1 %
// once the running powers have settled (the last 60 s): measured 2.5 % of
// the remover's RMS, bounded here at 5 %.
TEST(LinearStage, EqualsTheNlmsColumn) {
  const auto m = ring_at(0.0);
  auto config = dnf::CancellerConfig::defaults_for(250.0);
  config.guard.enabled = false;
  config.dnf.learning_rate = 1e-12;
  ASSERT_EQ(config.dnf.linear_rate, 0.05);  // the NLMS column's default step
  dnf::NoiseCanceller chain(config);
  const auto nlms = chain.index_of("nlms");
  ASSERT_TRUE(nlms.has_value());
  const std::size_t from = m.inner.size() - static_cast<std::size_t>(60 * 250.0);
  double difference = 0, remover = 0;
  for (std::size_t i = 0; i < m.inner.size(); ++i) {
    const auto row = chain.process(m.inner[i], m.outer[i]);
    if (i < from) continue;
    difference += std::pow(row[dnf::NoiseCanceller::kDnf] - row[*nlms], 2);
    remover += std::pow(row[0] - row[*nlms], 2);
  }
  EXPECT_LT(std::sqrt(difference / remover), 0.05);
}

// The net on the linear stage's residual adds what a linear filter cannot
// predict: on the ring model's compressed inner path (tanh, knee 3 x the
// noise's RMS outside bursts) the default chain beats its own NLMS column
// by more than 1 dB (measured +2.7 dB on sim-rate's 250 Hz member;
// docs/design/signal-preservation.md, attempt 11), and the net's part of the
// remover is a real share of it.
TEST(LinearStage, TheNetAddsTheNonlinearPart) {
  const auto sim = datasets::simulate({.seconds = 120.0, .seed = 3, .crosstalk = 0.15, .nonlinear_knee = 3.0});
  const auto config = dnf::CancellerConfig::defaults_for(sim.fs);
  dnf::NoiseCanceller chain(config);
  const auto nlms = chain.index_of("nlms");
  ASSERT_TRUE(nlms.has_value());
  std::vector<double> in, out, linear;
  double net_power = 0, remover_power = 0;
  for (std::size_t i = 0; i < sim.inner.size(); ++i) {
    const auto row = chain.process(sim.inner[i], sim.outer[i]);
    in.push_back(row[0]);
    out.push_back(row[dnf::NoiseCanceller::kDnf]);
    linear.push_back(row[*nlms]);
    net_power += chain.dnf().net_remover() * chain.dnf().net_remover();
    remover_power += chain.dnf().remover() * chain.dnf().remover();
  }
  const auto truth = dnf::clean_as_output(sim.clean, config);
  const std::size_t from = out.size() - static_cast<std::size_t>(60 * sim.fs);
  const double dnf_db = si_snr_db(out, truth, from), nlms_db = si_snr_db(linear, truth, from);
  EXPECT_GT(dnf_db, nlms_db + 1.0) << "DNF " << dnf_db << " dB, NLMS " << nlms_db << " dB";
  EXPECT_GT(std::sqrt(net_power / remover_power), 0.1);
}

// The guard's bands: a remover that is the noise in one band and junk of
// its own in another is kept where it matches and shrunk where it is junk.
// Not to nothing: the 2nd-order tree's bands overlap, and the part of the
// junk that falls in a band dominated by the noise keeps that band's gain
// near 1 (measured: 100 Hz junk +16 dB over the input without bands, +3
// with them), which is why bands are off by default (attempt 11).
TEST(GuardBands, ShrinkTheRemoversJunkAndKeepWhatMatches) {
  const double fs = 250.0, pi = 3.14159265358979;
  std::vector<double> d, y;
  UniformNoise noise{99};
  for (int i = 0; i < 60 * 250; ++i) {
    const double t = i / fs, muscle = std::sin(2 * pi * 12 * t) + 0.3 * noise();
    d.push_back(0.05 * std::sin(2 * pi * 2.5 * t) + muscle);
    y.push_back(muscle + 0.8 * std::sin(2 * pi * 100 * t));  // the junk at 100 Hz is in no input
  }
  double junk_db[2] = {}, noise_db[2] = {};
  for (const bool bands : {false, true}) {
    // Noise at 12 Hz, junk at 100 Hz: three octaves apart, so that the
    // bands' 2nd-order edges barely mix them; the reference high-pass at 8 Hz.
    dnf::SignalGuard guard({.time_constant = 2.0 * fs, .bands = bands}, fs, 8.0);
    guard.watch_bands();
    std::vector<double> out;
    for (std::size_t i = 0; i < d.size(); ++i) out.push_back(guard.apply(d[i], y[i], true, true));
    const auto from = static_cast<std::size_t>(10 * fs);
    const auto changes = dsp::octave_band_changes(std::span<const double>(d).subspan(from),
                                                  std::span<const double>(out).subspan(from), fs);
    double at_12 = 0, at_100 = 0;
    for (const auto& b : changes) {
      if (b.low <= 12 && b.high > 12) at_12 = b.change_db();
      if (b.low <= 100 && b.high > 100) at_100 = b.change_db();
    }
    junk_db[bands] = at_100;
    noise_db[bands] = at_12;
    // The guard watches the same rule live: without bands, the junk's band is its worst.
    if (!bands) {
      const auto worst = guard.worst_band_recent();
      ASSERT_TRUE(worst.has_value());
      EXPECT_LE(worst->low, 100.0);
      EXPECT_GT(worst->high, 100.0);
      EXPECT_GT(worst->change_db(), 3.0);
      EXPECT_TRUE(guard.worst_band_overall().has_value());
    }
    if (bands) {
      EXPECT_EQ(guard.band_gains().size(), guard.band_edges().size() + 1);
    }
  }
  EXPECT_GT(junk_db[0], 10.0);               // without bands the junk is in the output
  EXPECT_LT(junk_db[1], junk_db[0] - 10.0);  // with them most of it is not
  EXPECT_LT(noise_db[1], -10.0);             // and the noise is still removed
}

// Every baseline column through a guard of its own: on a quiet recording
// (20 dB input SNR) the guarded NLMS column keeps within 0.5 dB of the
// input, where the unguarded one loses more.
TEST(GuardBaselines, KeepAQuietRecordingFromTheBaselinesToo) {
  const auto m = ring_at(20.0);
  double change[2] = {};
  for (const bool guarded : {false, true}) {
    auto config = dnf::CancellerConfig::defaults_for(250.0);
    config.guard.baselines = guarded;
    dnf::NoiseCanceller chain(config);
    const auto nlms = *chain.index_of("nlms");
    std::vector<double> in, out;
    for (std::size_t i = 0; i < m.inner.size(); ++i) {
      const auto row = chain.process(m.inner[i], m.outer[i]);
      in.push_back(row[0]);
      out.push_back(row[nlms]);
    }
    const auto truth = dnf::clean_as_output(m.clean, config);
    const std::size_t from = out.size() - static_cast<std::size_t>(60 * 250.0);
    change[guarded] = si_snr_db(out, truth, from) - si_snr_db(in, truth, from);
  }
  EXPECT_LT(change[0], -0.5) << "the unguarded NLMS column no longer harms this recording: pick a harder one";
  EXPECT_GE(change[1], -0.5);
}

}  // namespace

namespace {

// The Wiener stage: an electrode that compresses (k tanh(x / k), knee at
// `knee` times the noise's RMS) after a linear path of the reference. With
// the net kept still, the linear stage alone leaves the compression's
// distortion; the stage's shapes of the linear prediction hold it (tanh(2z)
// is the 0.5-RMS knee exactly), so the residual noise falls by far more
// than the 6 dB asked (measured: -8.2 dB of the noise left by the linear
// stage alone, -21.8 dB with the Wiener stage). The signal, a 3 Hz
// sine below the stage's 40 Hz learning band, is kept. On a linear path
// the stage has nothing to learn and changes the residual by under 0.5 dB
// (measured 0.2 dB, at -49 dB of the noise).
double wiener_residual_db(double knee, double wiener_rate, double* kept = nullptr) {
  const double fs = 250.0, pi = 3.14159265358979;
  dnf::DnfConfig c;
  c.taps = 8;
  c.signal_delay = 0;
  c.learning_rate = 1e-12;
  c.linear_rate = 0.05;
  c.wiener_rate = wiener_rate;
  c.wiener_highpass = 40.0 / fs;
  c.power_time_constant = 2500.0;
  dnf::DeepNeuronalFilter f(c);
  dsp::BiquadCascade<double> muscle_band(dsp::butterworth_highpass(4, fs, 40.0));
  UniformNoise noise{7};
  const double rms = 0.5 / std::sqrt(3.0) * 0.8;  // of the high-passed uniform noise, about
  double residual = 0, noise_power = 0, signal_in = 0, signal_out = 0;
  const int n = 120 * 250, from = 60 * 250;
  for (int i = 0; i < n; ++i) {
    const double r = muscle_band.filter(noise());
    const double x = 2.0 * r;
    const double k = knee * 2.0 * rms;
    const double inner_noise = knee > 0 ? k * std::tanh(x / k) : x;
    const double signal = 0.05 * std::sin(2 * pi * 3.0 * i / fs);
    const double e = f.filter(signal + inner_noise, r);
    if (i >= from) {
      residual += (e - signal) * (e - signal);
      noise_power += inner_noise * inner_noise;
      signal_in += signal * signal;
      signal_out += e * signal;
    }
  }
  if (kept) *kept = signal_out / signal_in;
  return 10 * std::log10(residual / noise_power);
}

TEST(WienerStage, LearnsACompressingElectrodeAndKeepsTheSignal) {
  double kept = 0;
  const double linear_only = wiener_residual_db(0.5, 0.0), with_stage = wiener_residual_db(0.5, 0.03, &kept);
  EXPECT_LT(with_stage, linear_only - 6.0) << "linear stage alone " << linear_only << " dB, with the Wiener stage "
                                           << with_stage << " dB";
  EXPECT_NEAR(kept, 1.0, 0.05);
  EXPECT_NEAR(wiener_residual_db(0.0, 0.03), wiener_residual_db(0.0, 0.0), 0.5);
}

}  // namespace
