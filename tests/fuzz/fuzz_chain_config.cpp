// The chain settings of `dnfkit clean --config` (pipeline::ChainSettings on
// pipeline::TomlReader), read as clean reads them: the file's sections,
// each [[channel]]'s own tables and label, [input] fs (positive, else 250),
// then resolved over the defaults for that rate and built into a chain.

#include "dnfkit/pipeline/chain.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace dnfkit;

void read_config(const std::filesystem::path& file) {
  const auto root = pipeline::TomlReader::parse_file(file);
  const pipeline::TomlReader reader(file.string());
  pipeline::ChainSettings settings;
  if (const auto* channels = root["channel"].as_array()) {
    for (std::size_t i = 0; i < channels->size(); ++i) {
      const auto* channel = (*channels)[i].as_table();
      if (!channel) continue;
      const std::string where = "channel[" + std::to_string(i) + "].";
      (void)pipeline::channel_label(*channel, reader, where);
      settings.read(*channel, reader, where);
    }
  }
  settings.read(root, reader);
  double fs = 250.0;
  if (const auto* input = reader.table(root, "", "input")) {
    if (const auto given = reader.number(*input, "input.", "fs"); given && *given > 0) fs = *given;
  }
  const pipeline::Chain chain(settings.resolve(fs));
  // Every setting the file gave must have survived into the chain.
  try {
    settings.check_matches(chain.config(), "the resolved chain");
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::check(false, "the resolved chain has the settings that were read");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fuzz::scratch_file(fuzz::bytes(data, size), ".toml");
  fuzz::parse_or_reject([&] { read_config(file); });
  return 0;
}
