// `dnfkit quality --families`: the benchmark families
// (datasets/families.hpp), each member scored signal-aware for the inner
// channel, the DNF and the baselines, in a tuning and a report part; the
// do-no-harm targets checked on both, and the monitor's confusion matrix.

#include "quality_families.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "dnfkit/datasets/families.hpp"
#include "dnfkit/dsp/beat_snr.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "quality_scores.hpp"

namespace dnfkit::tools {
namespace {

using datasets::BenchmarkCase;
using datasets::FamilyPart;

const char* part_name(FamilyPart p) { return p == FamilyPart::tuning ? "tuning" : "report"; }

// The do-no-harm rule (the benchmark notes): at most 0.5 dB below the input
// in the signal-aware measure, and at least 95 % of the signal kept.
constexpr double kHarmDb = -0.5, kKeptAtLeast = 0.95;

struct Score {
  double change_db = 0;  ///< signal-aware change over the inner channel
  double kept = 1;       ///< gain on the truth over the input's, or the beat kept
  [[nodiscard]] bool harmed() const { return !(change_db >= kHarmDb) || !(kept >= kKeptAtLeast); }
};

constexpr std::size_t kDnf = kDnfOutput;

// The linear baselines a DNF is held against (the benchmark notes: "the
// best of the linear baselines dnfkit ships"): the learning ones.
const std::vector<std::size_t>& linear_outputs() {
  static const auto linear = [] {
    std::vector<std::size_t> k;
    for (std::size_t i = 0; i < scored_outputs().size(); ++i) {
      if (scored_outputs()[i].learns) k.push_back(i);
    }
    if (k.empty()) throw std::logic_error("no learning baseline is registered to judge the DNF against");
    return k;
  }();
  return linear;
}

// The member classes of ../shared/docs/benchmarks.md: noisy is an input
// SI-SNR of at most 10 dB; the whole-band rule allows 0.5 dB over the input
// in any octave.
constexpr double kNoisyDb = 10.0, kBandDb = 0.5;

struct CaseResult {
  const BenchmarkCase* c = nullptr;
  std::vector<Score> score = std::vector<Score>(scored_outputs().size());
  bool warned = false;
  double input_db = 0;                 ///< the input's signal-aware figure (SI-SNR; NaN for ECG)
  /// Each output's worst octave band over the input's, dB.
  std::vector<double> band_db = std::vector<double>(scored_outputs().size());
  std::vector<double> layer_distance;  ///< the DNF's, per layer
  double net_share = 0, wiener_share = 0;
  double ceiling_db = std::nan("");    ///< the truth-aware linear ceiling's change (NaN for ECG)
  [[nodiscard]] bool noisy() const { return input_db <= kNoisyDb; }
  /// The member's best linear baseline (by change).
  [[nodiscard]] std::size_t best_linear() const {
    std::size_t best = linear_outputs().front();
    for (const auto k : linear_outputs()) {
      if (score[k].change_db > score[best].change_db) best = k;
    }
    return best;
  }
  /// The member-by-member rule: at least max(0, best linear) - 1 dB, and
  /// kept at least min(0.95, the best linear's) - 0.01.
  [[nodiscard]] bool below_linear() const {
    const auto& b = score[best_linear()];
    return !(score[kDnf].change_db >= std::max(0.0, b.change_db) - 1.0) ||
           !(score[kDnf].kept >= std::min(kKeptAtLeast, b.kept) - 0.01);
  }
};

CaseResult score_case(const BenchmarkCase& c, const pipeline::ChainConfig& config) {
  const auto out = run_chain(config, c.inner, c.outer);
  CaseResult r{.c = &c, .warned = out.warned, .input_db = std::nan(""), .layer_distance = out.layer_distance,
               .net_share = out.net_share, .wiener_share = out.wiener_share};
  // The whole-band rule over the scored stretch (after learning has begun).
  const auto whole_from = std::min(config.canceller.dnf.warmup, c.inner.size());
  const auto after = [&](const std::vector<double>& x) { return std::span<const double>(x).subspan(whole_from); };
  for (std::size_t k = 0; k < scored_outputs().size(); ++k) {
    const auto bands = dsp::octave_band_changes(after(out.column[0]), after(out.column[k]), c.fs);
    const auto* worst = dsp::worst_band(bands);
    r.band_db[k] = worst ? worst->change_db() : 0.0;
  }
  if (c.score == datasets::CaseScore::truth) {
    const auto truth = dnf::clean_as_output(c.truth, config.canceller);
    const auto from = scored_from(c.inner.size(), c.fs);
    const auto input = in_band(out.column[0], truth, c.fs, from);
    r.input_db = input.si_snr_db;
    for (std::size_t k = 0; k < scored_outputs().size(); ++k) {
      const auto s = in_band(out.column[k], truth, c.fs, from);
      r.score[k] = {s.si_snr_db - input.si_snr_db, s.gain / input.gain};
    }
    const auto& dnf = config.canceller.dnf;
    r.ceiling_db = linear_ceiling(out.column[0], out.reference, truth, dnf.taps, dnf.delay(), c.fs, from).si_snr_db -
                   input.si_snr_db;
  } else {
    const dsp::BeatSnrConfig beats{.fs = c.fs};
    const auto& input = out.column[0];
    const auto peaks = dsp::find_r_peaks(input, beats);
    const double base = dsp::beat_locked_snr(input, input, peaks, beats).snr_db;
    for (std::size_t k = 0; k < scored_outputs().size(); ++k) {
      const auto s = dsp::beat_locked_snr(out.column[k], input, peaks, beats);
      r.score[k] = {s.snr_db - base, s.beat_kept};
    }
  }
  return r;
}

struct Tally {
  std::vector<double> sum, worst, lowest_kept, worst_band;
  std::size_t n = 0, warned = 0, below_linear = 0;
  std::vector<std::size_t> harmed;
  double input_db = 0, net_share = 0, wiener_share = 0, ceiling_db = 0;
  std::size_t ceilings = 0;  ///< members with a ceiling (scored on the truth)
  std::vector<double> layer_distance;
  Tally() {
    const auto outputs = scored_outputs().size();
    sum.assign(outputs, 0.0);
    worst.assign(outputs, 1e300);
    lowest_kept.assign(outputs, 1e300);
    worst_band.assign(outputs, -1e300);
    harmed.assign(outputs, 0);
  }
  void add(const CaseResult& r) {
    ++n;
    warned += r.warned;
    below_linear += r.below_linear();
    input_db += r.input_db;
    net_share += r.net_share;
    wiener_share += r.wiener_share;
    if (std::isfinite(r.ceiling_db)) {
      ceiling_db += r.ceiling_db;
      ++ceilings;
    }
    layer_distance.resize(std::max(layer_distance.size(), r.layer_distance.size()), 0.0);
    for (std::size_t l = 0; l < r.layer_distance.size(); ++l) layer_distance[l] += r.layer_distance[l];
    for (std::size_t k = 0; k < scored_outputs().size(); ++k) {
      sum[k] += r.score[k].change_db;
      worst[k] = std::min(worst[k], r.score[k].change_db);
      lowest_kept[k] = std::min(lowest_kept[k], r.score[k].kept);
      harmed[k] += r.score[k].harmed();
      worst_band[k] = std::max(worst_band[k], r.band_db[k]);
    }
  }
  [[nodiscard]] double mean(std::size_t k) const { return n ? sum[k] / static_cast<double>(n) : 0.0; }
  [[nodiscard]] double best_linear_mean() const {
    double best = -1e300;
    for (const auto k : linear_outputs()) best = std::max(best, mean(k));
    return best;
  }
  [[nodiscard]] double per_case(double total) const { return n ? total / static_cast<double>(n) : 0.0; }
  /// The mean truth-aware linear ceiling, NaN unless every member has one.
  [[nodiscard]] double ceiling_mean() const {
    return ceilings == n && n ? ceiling_db / static_cast<double>(n) : std::nan("");
  }
};

struct Confusion {
  std::size_t warned_harmed = 0, quiet_harmed = 0, warned_fine = 0, quiet_fine = 0;
  void add(bool warned, bool harmed) {
    (harmed ? (warned ? warned_harmed : quiet_harmed) : (warned ? warned_fine : quiet_fine))++;
  }
  void print(const char* what) const {
    const auto harmed = warned_harmed + quiet_harmed, fine = warned_fine + quiet_fine;
    std::printf("  %-34s harmed %3zu (warned %3zu, recall %s), fine %3zu (warned %3zu, false alarms %5.1f %%)\n", what, harmed,
                warned_harmed, harmed ? (std::to_string(100 * warned_harmed / harmed) + " %").c_str() : "n/a", fine,
                warned_fine, fine ? 100.0 * static_cast<double>(warned_fine) / static_cast<double>(fine) : 0.0);
  }
};

void print_family(const std::string& family, const std::vector<CaseResult>& results) {
  std::printf("\nfamily %s [signal-aware]: change over the inner channel, dB (mean, worst) and lowest kept; "
              "harmed = below %.1f dB or kept < %.2f\n  %-16s %-7s %3s", family.c_str(), kHarmDb, kKeptAtLeast, "member",
              "part", "n");
  for (std::size_t k = 1; k < scored_outputs().size(); ++k) std::printf(" %27s", scored_outputs()[k].title.c_str());
  std::printf(" %6s %5s %8s %8s %9s  %s\n", "warned", "below", "input", "ceiling", "DNF band",
              "Wiener and net share, layer distances");
  std::vector<std::pair<std::string, FamilyPart>> keys;
  std::map<std::pair<std::string, FamilyPart>, Tally> tallies;
  for (const auto& r : results) {
    const auto key = std::make_pair(r.c->member, r.c->part);
    if (!tallies.contains(key)) keys.push_back(key);
    tallies[key].add(r);
  }
  for (const auto& key : keys) {
    const auto& t = tallies[key];
    std::printf("  %-16s %-7s %3zu", key.first.c_str(), part_name(key.second), t.n);
    for (std::size_t k = 1; k < scored_outputs().size(); ++k) {
      std::printf("   %+6.2f %+6.2f %5.2f h%-3zu", t.mean(k), t.worst[k], t.lowest_kept[k], t.harmed[k]);
    }
    std::printf(" %6zu %5zu %+8.2f %+8.2f %+9.2f  %.2f %.2f,", t.warned, t.below_linear, t.per_case(t.input_db),
                t.ceiling_mean(), t.worst_band[kDnf], t.per_case(t.wiener_share), t.per_case(t.net_share));
    for (const double d : t.layer_distance) std::printf(" %.3g", t.per_case(d));
    std::printf("\n");
  }
}

}  // namespace

int run_families(const FamiliesOptions& o, const std::function<pipeline::ChainConfig(double)>& chain) {
  std::vector<std::string> families;
  for (const auto& f : o.families) {
    if (!f.empty()) families.push_back(f);
  }
  if (families.empty() || std::find(families.begin(), families.end(), "all") != families.end()) {
    families = datasets::family_names();
  }
  const datasets::FamilyConfig config{.datasets = o.datasets, .sim_seconds = o.sim_seconds};
  std::ofstream cases_out;
  if (!o.cases_file.empty()) {
    cases_out.open(o.cases_file);
    if (!cases_out) throw std::runtime_error(o.cases_file + ": cannot write");
    cases_out << "family\tmember\tname\tpart\tscore\tquiet\twarned";
    for (const auto& s : scored_outputs()) cases_out << '\t' << s.title << "_change_db\t" << s.title << "_kept";
    cases_out << "\tlinear_ceiling_change_db\n";
  }
  Confusion confusion[2];
  struct Target {
    std::string what;
    bool held;
  };
  std::vector<Target> targets;
  std::size_t skipped = 0;
  for (const auto& family : families) {
    std::vector<BenchmarkCase> cases;
    if (datasets::family_needs_datasets(family) && !std::filesystem::is_directory(o.datasets)) {
      std::printf("\nfamily %s: needs the shared recordings, %s not found, skipped\n", family.c_str(), o.datasets.c_str());
      ++skipped;
      continue;
    }
    cases = datasets::family_cases(family, config);
    std::vector<CaseResult> results;
    for (const auto& c : cases) {
      if (o.part && c.part != *o.part) continue;
      results.push_back(score_case(c, chain(c.fs)));
      const auto& r = results.back();
      confusion[c.part == FamilyPart::report].add(r.warned, r.score[kDnf].harmed());
      if (cases_out) {
        cases_out << c.family << '\t' << c.member << '\t' << c.name << '\t' << part_name(c.part) << '\t'
                  << (c.score == datasets::CaseScore::truth ? "truth" : "ecg_beats") << '\t' << c.quiet << '\t' << r.warned;
        for (const auto& s : r.score) cases_out << '\t' << s.change_db << '\t' << s.kept;
        cases_out << '\t' << r.ceiling_db << '\n';
      }
    }
    print_family(family, results);
    // The targets of issues 23 and 34, per part.
    const auto nonlinear_member = [&](const CaseResult& r) {
      return family == "eeg-knee" || family == "sim-rate" || (family.ends_with("-path") && r.c->member == "nonlinear");
    };
    for (const auto part : {FamilyPart::tuning, FamilyPart::report}) {
      Tally all, quiet, noisy, nonlinear_noisy;
      for (const auto& r : results) {
        if (r.c->part != part) continue;
        all.add(r);
        if (r.c->quiet) quiet.add(r);
        if (r.noisy()) (nonlinear_member(r) ? nonlinear_noisy : noisy).add(r);
      }
      if (all.n == 0) continue;
      const std::string where = family + " " + part_name(part);
      char text[320];
      std::snprintf(text, sizeof text, "%s: no member harmed by the DNF (%zu of %zu harmed; worst %+.2f dB, kept %.2f)",
                    where.c_str(), all.harmed[kDnf], all.n, all.worst[kDnf], all.lowest_kept[kDnf]);
      targets.push_back({text, all.harmed[kDnf] == 0});
      if (quiet.n > 0) {
        std::snprintf(text, sizeof text, "%s: quiet members within 0.5 dB of the input (worst %+.2f dB over %zu)",
                      where.c_str(), quiet.worst[kDnf], quiet.n);
        targets.push_back({text, quiet.worst[kDnf] >= -0.5});
      }
      std::snprintf(text, sizeof text,
                    "%s: every member at least max(0, its best linear) - 1 dB, kept min(0.95, its) - 0.01 (%zu of %zu below)",
                    where.c_str(), all.below_linear, all.n);
      targets.push_back({text, all.below_linear == 0});
      std::snprintf(text, sizeof text, "%s: no octave band of the DNF above the input + %.1f dB (worst %+.2f dB)",
                    where.c_str(), kBandDb, all.worst_band[kDnf]);
      targets.push_back({text, all.worst_band[kDnf] <= kBandDb});
      for (const auto* t : {&noisy, &nonlinear_noisy}) {
        if (t->n == 0) continue;
        const double margin = t == &noisy ? 0.5 : 1.5;
        // The truth-aware linear ceiling beside it: where the target lies
        // above it, only the part of the noise no linear filter predicts can
        // make it up.
        const double ceiling = t->ceiling_mean();
        char beside[96] = "";
        if (!std::isnan(ceiling)) {
          std::snprintf(beside, sizeof beside, "; truth-aware linear ceiling %+.2f%s", ceiling,
                        t->best_linear_mean() + margin > ceiling ? ", the target above it" : "");
        }
        std::snprintf(text, sizeof text, "%s: %s members (input <= 10 dB), DNF mean %+.2f dB >= best linear %+.2f + %.1f (over %zu%s)",
                      where.c_str(), t == &noisy ? "noisy" : "nonlinear-path noisy", t->mean(kDnf), t->best_linear_mean(),
                      margin, t->n, beside);
        targets.push_back({text, t->mean(kDnf) >= t->best_linear_mean() + margin});
      }
    }
  }
  std::printf("\ntargets (issues 23 and 34), each family and part:\n");
  std::size_t missed = 0;
  for (const auto& t : targets) {
    std::printf("  %-6s %s\n", t.held ? "held" : "MISSED", t.what.c_str());
    missed += !t.held;
  }
  std::printf("\nthe do-no-harm monitor against the truth (harmed: the DNF's change below %.1f dB or kept < %.2f):\n",
              kHarmDb, kKeptAtLeast);
  confusion[0].print("tuning part");
  confusion[1].print("report part");
  std::printf("\n%zu of %zu targets missed%s\n", missed, targets.size(),
              skipped ? (", " + std::to_string(skipped) + " families skipped").c_str() : "");
  return 0;
}

}  // namespace dnfkit::tools
