#include "snr_summary.hpp"

#include <cstdio>

namespace dnfkit::tools {
namespace {

std::vector<double> snr_of(const SnrSummary& s, std::size_t column) {
  std::vector<double> v;
  for (const auto& r : s.recordings) v.push_back(r.columns.at(column).snr_db);
  return v;
}

nlohmann::json test_json(const std::optional<dsp::PairedTest>& t) {
  if (!t) return nullptr;
  return {{"statistic", t->statistic}, {"p", t->p_value}, {"n", t->n}, {"exact", t->exact}};
}

}  // namespace

SnrSummary summarise_snr(std::vector<std::string> columns, std::vector<SnrRecording> recordings,
                         const dsp::PaperSnrConfig& config) {
  SnrSummary s{std::move(columns), std::move(recordings), config, {}, {}};
  s.improvement.resize(s.columns.size());
  for (std::size_t c = 0; c < s.columns.size(); ++c) {
    for (const auto& r : s.recordings) s.improvement[c].push_back(r.columns.at(c).snr_db - r.columns.at(0).snr_db);
  }
  const auto compare = [&](std::size_t a, std::size_t b) {
    SnrComparison cmp{s.columns[a], s.columns[b], {}, {}, {}};
    const auto x = snr_of(s, a), y = snr_of(s, b);
    if (s.recordings.size() < 2) {
      cmp.why_not = "needs at least two recordings";
    } else {
      try {
        cmp.wilcoxon = dsp::wilcoxon_signed_rank(x, y);
        cmp.t = dsp::paired_t_test(x, y);
      } catch (const std::invalid_argument& e) {
        cmp.why_not = e.what();
      }
    }
    s.comparisons.push_back(std::move(cmp));
  };
  for (std::size_t c = 1; c < s.columns.size(); ++c) compare(c, 0);
  for (std::size_t a = 1; a < s.columns.size(); ++a) {
    for (std::size_t b = a + 1; b < s.columns.size(); ++b) compare(a, b);
  }
  return s;
}

std::string snr_text(const SnrSummary& s) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line,
                "SNR (thesis eq. 7.19): signal = median of the squared average %g..%g s after each trigger "
                "(1 s windows, no baseline); noise = Welch 1 Hz bins summed over %g..%g Hz; first %g s skipped\n",
                s.config.signal_from, s.config.signal_to, s.recordings.empty() ? s.config.band_low : s.recordings[0].columns[0].band_low,
                s.recordings.empty() ? s.config.band_high : s.recordings[0].columns[0].band_high, s.config.evoked.start);
  out += line;
  std::snprintf(line, sizeof line, "%-32s %7s", "recording", "epochs");
  out += line;
  for (const auto& c : s.columns) {
    std::snprintf(line, sizeof line, " %10s", (c + " dB").c_str());
    out += line;
  }
  for (std::size_t c = 1; c < s.columns.size(); ++c) {
    std::snprintf(line, sizeof line, " %12s", ("d" + s.columns[c]).c_str());
    out += line;
  }
  out += "\n";
  for (std::size_t r = 0; r < s.recordings.size(); ++r) {
    std::snprintf(line, sizeof line, "%-32s %7zu", s.recordings[r].name.c_str(), s.recordings[r].columns[0].epochs);
    out += line;
    for (const auto& c : s.recordings[r].columns) {
      std::snprintf(line, sizeof line, " %10.2f", c.snr_db);
      out += line;
    }
    for (std::size_t c = 1; c < s.columns.size(); ++c) {
      std::snprintf(line, sizeof line, " %+12.2f", s.improvement[c][r]);
      out += line;
    }
    out += "\n";
  }
  out += "\nimprovement over " + s.columns[0] + " (dB, mean +- sd over " + std::to_string(s.recordings.size()) +
         " recordings):\n";
  for (std::size_t c = 1; c < s.columns.size(); ++c) {
    if (s.recordings.size() > 1) {
      std::snprintf(line, sizeof line, "  %-10s %+6.2f +- %.2f\n", s.columns[c].c_str(), dsp::mean(s.improvement[c]),
                    dsp::sample_sd(s.improvement[c]));
    } else {
      std::snprintf(line, sizeof line, "  %-10s %+6.2f (no sd from one recording)\n", s.columns[c].c_str(),
                    dsp::mean(s.improvement[c]));
    }
    out += line;
  }
  out += "paired tests of the SNR (two-sided):\n";
  for (const auto& cmp : s.comparisons) {
    if (!cmp.wilcoxon) {
      std::snprintf(line, sizeof line, "  %-8s vs %-8s  not done: %s\n", cmp.a.c_str(), cmp.b.c_str(), cmp.why_not.c_str());
    } else {
      std::snprintf(line, sizeof line, "  %-8s vs %-8s  Wilcoxon T = %g, p = %.4g (%s); paired t = %.3f, p = %.4g\n",
                    cmp.a.c_str(), cmp.b.c_str(), cmp.wilcoxon->statistic, cmp.wilcoxon->p_value,
                    cmp.wilcoxon->exact ? "exact" : "normal approx.", cmp.t->statistic, cmp.t->p_value);
    }
    out += line;
  }
  return out;
}

nlohmann::json snr_json(const SnrSummary& s) {
  nlohmann::json j;
  const auto& first = s.recordings.front().columns.front();
  j["band"] = {first.band_low, first.band_high};
  j["start"] = s.config.evoked.start;
  j["signal_window"] = {s.config.signal_from, s.config.signal_to};
  j["columns"] = s.columns;
  j["recordings"] = nlohmann::json::array();
  for (std::size_t r = 0; r < s.recordings.size(); ++r) {
    nlohmann::json rec{{"name", s.recordings[r].name}, {"epochs", s.recordings[r].columns[0].epochs}};
    for (std::size_t c = 0; c < s.columns.size(); ++c) {
      const auto& v = s.recordings[r].columns[c];
      rec["snr_db"][s.columns[c]] = v.snr_db;
      rec["signal_power"][s.columns[c]] = v.signal_power;
      rec["noise_power"][s.columns[c]] = v.noise_power;
      if (c > 0) rec["improvement_db"][s.columns[c]] = s.improvement[c][r];
    }
    j["recordings"].push_back(rec);
  }
  for (std::size_t c = 1; c < s.columns.size(); ++c) {
    j["summary"][s.columns[c]] = {{"mean", dsp::mean(s.improvement[c])},
                                  {"sd", s.recordings.size() > 1 ? nlohmann::json(dsp::sample_sd(s.improvement[c])) : nlohmann::json(nullptr)},
                                  {"n", s.recordings.size()}};
  }
  j["tests"] = nlohmann::json::array();
  for (const auto& cmp : s.comparisons) {
    j["tests"].push_back({{"a", cmp.a}, {"b", cmp.b}, {"wilcoxon", test_json(cmp.wilcoxon)}, {"t", test_json(cmp.t)},
                          {"not_done", cmp.why_not.empty() ? nlohmann::json(nullptr) : nlohmann::json(cmp.why_not)}});
  }
  return j;
}

}  // namespace dnfkit::tools
