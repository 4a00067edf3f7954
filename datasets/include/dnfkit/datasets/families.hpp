#pragma once
// Benchmark families (the definitions are in the project's
// benchmark notes, "Benchmark families and the tuning/report split"): sets
// of recordings with the truth known, each family varying one thing over
// its range, each member split by recording and seed into a tuning part
// (where defaults may be chosen) and a report part (where they must hold).
//
// The families:
//   sim-leak    the ring simulation, the signal's leak into the ring 0-50 %
//   sim-level   the same, noise from -10 to +20 dB input SNR (1-40 Hz)
//   sim-type    bursty (jaw clench, 5x for 1.5 s every 15 s) or tonic noise
//   sim-path    a linear or a nonlinear (tanh) noise path to the inner electrode
//   eeg-level   ring-eeg recordings with real EMG (eeg_emg.hpp) at -10..+20 dB
//   eeg-leak    the same at 0 dB with 0-50 % of the EEG leaking into the ring
//   eeg-type    bursty or tonic EMG
//   eeg-path    linear or nonlinear inner path
//   ecg-level   a template ECG of each ecg-emg recording (its mean beat at its
//               own R-peaks: real morphology and rhythm, no muscle noise),
//               the reference carrying the beat's real QRS trace, with real
//               EMG from another recording added, -10..+20 dB
//   ecg-trace   the same at +20 dB (quiet), the trace times 0, 1 or 3
//   ecg-quiet   the quiet stretches as they are, the reference's QRS trace
//               strengthened by 0, 15 or 30 % of the ECG (no truth: scored
//               by the beat-locked SNR)
//   ecg-real    the ecg-emg recordings as they are (beat-locked SNR)
// The split: tuning = simulation seeds 1-2, ring-eeg subjects 1-3 with EMG
// from ecg-emg recordings 1-2, ecg-emg recordings 1-2 (each with the other's
// EMG); report = seeds 3-4, subjects 4-6 with EMG from recordings 3-4,
// recordings 3-4. The quiet stretch of a recording: the 80 s whose
// reference has the least power in 45-120 Hz (muscle only, no QRS). (A
// quiet stretch is not the truth for an added noise: the quietest 80 s of
// recordings 1 and 2 still carry muscle noise above the added noise at
// +20 dB; the template ECG is.)
//
// "Quiet" members have less noise than signal (input SNR above 0 dB, or a
// real quiet stretch): doing nothing is the right answer there.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace dnfkit::datasets {

enum class FamilyPart { tuning, report };
/// How a case is scored: against its truth (SI-SNR and gain in 1-40 Hz), or,
/// without one, by the ECG beat-locked SNR and beat kept.
enum class CaseScore { truth, ecg_beats };

struct BenchmarkCase {
  std::string family;  ///< "sim-leak", ...
  std::string member;  ///< what the family varies, at this case: "leak 0.3", "-10 dB", "tonic"
  std::string name;    ///< the recording or seed: "seed 3", "subject4-eyes-open"
  FamilyPart part = FamilyPart::tuning;
  CaseScore score = CaseScore::truth;
  bool quiet = false;  ///< less noise than signal
  double fs = 250.0;
  std::vector<double> inner, outer;
  std::vector<double> truth;  ///< the inner channel without the added noise (empty for ecg_beats)
};

struct FamilyConfig {
  std::filesystem::path datasets;  ///< ../shared/datasets (the families built from it need it)
  double sim_seconds = 120.0;
};

/// Every family's name, in the order above.
const std::vector<std::string>& family_names();
/// Whether a family is built from the shared recordings (it needs config.datasets).
bool family_needs_datasets(const std::string& family);

/// The cases of one family, tuning part first. Throws std::invalid_argument
/// for an unknown family and std::runtime_error naming the folder when the
/// recordings it needs are missing.
std::vector<BenchmarkCase> family_cases(const std::string& family, const FamilyConfig& config);

}  // namespace dnfkit::datasets
