#pragma once
// What a trigger event is, everywhere a trigger channel becomes events (the
// offline chain's annotations, the daemon's recording, its LSL markers and
// its live view): a change of the trigger's code to a non-zero code. The
// code is the value rounded to the nearest integer, so a digital input's
// codes (1, then 2: two events) and a 0/1 pulse from a table (its noise
// within +-0.5 of a level: one event) both work; a return to 0 ends an
// event and is none; a non-finite value (a bridged gap) changes nothing.

#include <cmath>

namespace dnfkit::dsp {

class TriggerOnsets {
 public:
  /// Takes the next value; true where it starts an event.
  bool onset(double value) noexcept {
    if (!std::isfinite(value)) return false;
    const double code = std::nearbyint(value);
    const bool starts = code != 0.0 && code != code_;
    code_ = code;
    return starts;
  }
  /// The code of the last finite value (0 before any).
  double code() const noexcept { return code_; }

 private:
  double code_ = 0.0;
};

}  // namespace dnfkit::dsp
