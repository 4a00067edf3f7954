#pragma once
// Number formatting for error messages: short, but exact enough to find the
// value again in the input (std::to_string(double) prints 1e-20 as 0.000000).

#include <cstdio>
#include <string>

namespace dnfkit::dsp {

inline std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

}  // namespace dnfkit::dsp
