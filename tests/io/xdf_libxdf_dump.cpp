// What libxdf (Debian's libxdf-dev, the reference reader of XDF) reads of a
// file, as JSON for tests/python/test_xdf.py: per stream its name, type,
// channels, rate, format, labels, stamps and (numeric streams) values;
// the string markers as libxdf's events. Usage: xdf_libxdf_dump FILE OUT.json

#include <xdf.h>

#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: xdf_libxdf_dump FILE OUT.json\n";
    return 2;
  }
  Xdf xdf;
  if (xdf.load_xdf(argv[1]) != 0) {
    std::cerr << "libxdf cannot load " << argv[1] << "\n";
    return 1;
  }
  nlohmann::json out = {{"streams", nlohmann::json::array()}, {"events", nlohmann::json::array()}};
  for (const auto& s : xdf.streams) {
    nlohmann::json labels = nlohmann::json::array();
    for (const auto& c : s.info.channels) labels.push_back(c.count("label") ? c.at("label") : "");
    out["streams"].push_back({{"name", s.info.name},
                              {"type", s.info.type},
                              {"channel_count", s.info.channel_count},
                              {"nominal_srate", s.info.nominal_srate},
                              {"channel_format", s.info.channel_format},
                              {"labels", labels},
                              {"clock_offsets", s.info.clock_offsets.size()},
                              {"time_stamps", s.time_stamps},
                              {"time_series", s.time_series}});
  }
  for (const auto& [event, stream] : xdf.eventMap) out["events"].push_back({{"text", event.first}, {"time", event.second}, {"stream", stream}});
  std::ofstream(argv[2]) << out.dump();
  return 0;
}
