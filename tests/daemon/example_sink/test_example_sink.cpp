// A sink added through the table alone (counting_sink.cpp and one line of
// sink_types.cpp): its table is read and checked, listed by --list-keys,
// accepted by `dnfkit clean --config`'s list of daemon tables, and the
// sink it makes gets the pipeline's frames and gaps, with nothing else
// touched.

#include <gtest/gtest.h>

#include <algorithm>

#include "config.hpp"
#include "frame_sink.hpp"
#include "pipeline.hpp"
#include "stream_server.hpp"
#include "support/reference.hpp"

using namespace dnfkit;
using namespace dnfkit::daemon;

namespace {

// A source of 20 frames, a gap of 5 and 10 frames more.
class TinySource final : public io::Source {
 public:
  [[nodiscard]] double fs() const override { return 250; }
  [[nodiscard]] const std::vector<io::ChannelInfo>& channels() const override { return channels_; }
  void run(io::SourceListener& listener, std::stop_token) override {
    const std::vector<double> v{1e-6, 2e-6};
    for (std::uint64_t k = 0; k < 20; ++k) listener.on_frame({k, std::chrono::steady_clock::now(), v});
    listener.on_gap({20, 5, "drop", true});
    for (std::uint64_t k = 25; k < 35; ++k) listener.on_frame({k, std::chrono::steady_clock::now(), v});
  }

 private:
  std::vector<io::ChannelInfo> channels_{{"inner", "V", 1e-3}, {"outer", "V", 1e-3}};
};

const std::string kConfig =
    "[source]\ntype = \"replay\"\nfile = \"example.tsv\"\nfs = 250\n"
    "[[channel]]\nlabel = \"Cz\"\nsignal = \"inner\"\nreference = \"outer\"\n[dnf]\ntaps = 5\n";

}  // namespace

TEST(ExampleSink, IsConfiguredListedMadeAndFedThroughTheTableAlone) {
  test::write_scratch_file("example.tsv", "inner\touter\n0\t0\n");
  const auto keys = config_keys();
  EXPECT_TRUE(std::binary_search(keys.begin(), keys.end(), "counting.every"));
  const auto tables = config_tables();
  EXPECT_NE(std::find(tables.begin(), tables.end(), "counting"), tables.end());
  // A key it does not take is refused, naming it.
  const auto bad = test::write_scratch_file("example-bad.toml", kConfig + "[counting]\nenabled = true\nevry = 2\n");
  try {
    (void)load_config(bad);
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::string(e.what()).starts_with(bad.string() + ":13: counting.evry: unknown key")) << e.what();
  }
  const auto config = load_config(test::write_scratch_file("example.toml", kConfig + "[counting]\nenabled = true\nevery = 10\n"));
  ASSERT_EQ(config.sinks.size(), 4u);
  EXPECT_EQ(config.sinks.back().settings->summary(), "every 10");
  // Made as dnfkitd makes its sinks, it gets what the pipeline hands on.
  TinySource source;
  Pipeline pipeline(config, source, [](const std::string&) {});
  auto on_any_port = config;  // ports the system picks: this test's own
  on_any_port.port = on_any_port.metadata_port = 0;
  StreamServer server(on_any_port, source.fs(), pipeline.description().frame_width(), [] { return std::string("{}"); });
  const SinkContext context{.config = config, .pipeline = pipeline, .server = server, .log = [](const std::string&) {}};
  for (const auto& sink : config.sinks) {
    if (auto made = sink.settings->make(context)) pipeline.add_sink(std::move(made));
  }
  pipeline.start();
  source.run(pipeline, {});
  const auto status = pipeline.status({});
  pipeline.stop();
  ASSERT_TRUE(status.contains("counting")) << status.dump();
  EXPECT_EQ(status["counting"]["frames"], 30);
  EXPECT_EQ(status["counting"]["gap_samples"], 5);
}
