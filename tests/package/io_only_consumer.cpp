// A consumer of dnfkit::io alone: io uses neither dsp nor dnf, so nothing of
// Eigen (include path, dnf's malloc test hook) may reach it.
#ifdef EIGEN_RUNTIME_NO_MALLOC
#error "dnfkit::io exports dnf's EIGEN_RUNTIME_NO_MALLOC to its consumers"
#endif
#if __has_include(<Eigen/Core>)
#error "dnfkit::io exports Eigen's include path to its consumers"
#endif

#include <dnfkit/io/live_recorder.hpp>
#include <dnfkit/io/table.hpp>

#include <cstdio>
#include <sstream>
#include <vector>

int main() {
  std::ostringstream text;
  const std::vector<double> column{1.0, 2.0};
  dnfkit::io::write_table(text, {"x"}, {&column});
  const auto cleaned = dnfkit::io::cleaned_recorder_channel("clean");
  const bool ok = text.str().find('x') != std::string::npos && cleaned.unit == "uV";
  std::printf("io-only consumer: %s\n", ok ? "ok" : "WRONG");
  return ok ? 0 : 1;
}
