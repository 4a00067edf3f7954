// dnfkitd: acquisition, cleaning, recording and streaming. main's part:
// the process (signals, limits, real-time priority), the configured source
// (source_types.hpp) and the pipeline (pipeline.hpp) with the TCP stream
// and the configured sinks (sink_types.hpp).

#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>

#include "config.hpp"
#include "dnfkit/dnf/kernels.hpp"
#include "pipeline.hpp"
#include "sinks/stream_sink.hpp"
#include "stream_server.hpp"

namespace dnfkit::daemon {
namespace {

// SCHED_FIFO for the calling thread; every thread started after it (the
// chains' workers and the acquisition thread, which also records) inherits
// it. The stream server runs on this thread.
void use_realtime_priority(const std::string& config_file, int priority) {
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
    const int error = errno;
    throw std::runtime_error(config_file + ": processing.realtime_priority = " + std::to_string(priority) +
                             ": cannot run under SCHED_FIFO (" + std::strerror(error) +
                             "); it needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least " + std::to_string(priority) +
                             " (systemd: LimitRTPRIO=, see daemon/dnfkitd.service), or set it to 0");
  }
}

void print_summary(const DaemonConfig& config, const Pipeline& pipeline) {
  const auto& stream = pipeline.description();
  std::printf("dnfkitd %s: %s source %s at %g Hz; %zu cleaned channel(s)", config.stream_id.c_str(),
              std::string(config.source_type->name).c_str(), config.source->origin().c_str(), stream.fs,
              config.channels.size());
  for (const auto& c : config.channels) {
    std::string refs;
    for (const auto& r : c.references) refs += (refs.empty() ? "" : ", ") + r;
    std::printf(" %s = DNF(%s; %s)", c.label.c_str(), c.signal.c_str(), refs.c_str());
  }
  std::printf("%s%s; %zu streamed value(s) per frame; stream on %s:%u (metadata %u)%s",
              config.trigger.empty() ? "" : " + trigger ", config.trigger.c_str(), stream.frame_width(),
              config.address.c_str(), config.port, config.metadata_port, config.counter ? ", with sample counters" : "");
  for (const auto& sink : config.sinks) {
    std::printf("; %s %s", std::string(sink.type->title).c_str(), sink.settings->summary().c_str());
  }
  std::printf("\n");
  std::fflush(stdout);
}

// A failed write past a file-size limit (RLIMIT_FSIZE) is an error the
// recorder handles, not a signal that kills the daemon; and the waiting
// rooms of the ports need file descriptors beyond the 1024 of a default
// soft limit.
void prepare_process() {
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit files{};
  if (::getrlimit(RLIMIT_NOFILE, &files) == 0 && files.rlim_cur < files.rlim_max) {
    files.rlim_cur = std::min<rlim_t>(files.rlim_max, 65536);
    (void)::setrlimit(RLIMIT_NOFILE, &files);
  }
}

void log_to_stderr(const std::string& message) { std::fprintf(stderr, "dnfkitd: %s\n", message.c_str()); }

// A configuration the daemon cannot read or accept: bad usage, exit 2 as a
// bad flag is; what fails after it (a device, a port) exits 1.
struct ConfigurationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int run(const std::string& config_file, bool check_only) {
  const auto config = [&] {
    try {
      return load_config(config_file);
    } catch (const std::exception& e) {
      throw ConfigurationError(e.what());
    }
  }();
  if (config.realtime_priority > 0 && !check_only) use_realtime_priority(config_file, config.realtime_priority);
  const auto source = config.source->open(config, check_only);
  // The channels found among the source's and the chains resolved at its
  // rate: the configuration's to answer for too.
  const auto made = [&] {
    try {
      return std::make_unique<Pipeline>(config, *source, log_to_stderr);
    } catch (const std::exception& e) {
      throw ConfigurationError(e.what());
    }
  }();
  Pipeline& pipeline = *made;
  for (const auto& sink : config.sinks) {
    try {
      sink.settings->check(config, pipeline.description());
    } catch (const std::exception& e) {
      throw ConfigurationError(e.what());
    }
  }
  if (check_only) {
    std::printf("%s: configuration OK (%zu channel(s), stream id %s)\n", config_file.c_str(), config.channels.size(),
                config.stream_id.c_str());
    return 0;
  }
  // The sinks: the stream, then the configured ones in the table's order
  // (sink_types.hpp: those that bind ports first, so that a taken port
  // stops the daemon before a recording is opened).
  StreamServer server(config, source->fs(), pipeline.description().frame_width(),
                      [&] { return stream_metadata(config, pipeline, server).dump(); });
  pipeline.add_sink(std::make_unique<StreamSink>(server, config.counter));
  const SinkContext context{.config = config, .pipeline = pipeline, .server = server, .log = log_to_stderr};
  for (const auto& sink : config.sinks) {
    if (auto made_sink = sink.settings->make(context)) pipeline.add_sink(std::move(made_sink));
  }
  pipeline.start();
  print_summary(config, pipeline);

  std::jthread acquisition([&](std::stop_token stop) {
    try {
      source->run(pipeline, stop);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "dnfkitd: source failed: %s\n", e.what());
    }
    if (!stop.stop_requested()) {
      std::fprintf(stderr, "dnfkitd: the source ended\n");
      server.stop();
    }
  });
  server.run(
      [&] {
        std::fprintf(stderr, "dnfkitd: stopping\n");
        acquisition.request_stop();
        server.stop();
      },
      [&] { (void)pipeline.save_chains("SIGHUP"); });
  acquisition.request_stop();
  acquisition.join();
  pipeline.stop();
  std::fprintf(stderr, "dnfkitd: stopped\n");
  return 0;
}

}  // namespace
}  // namespace dnfkit::daemon

int main(int argc, char** argv) {
  CLI::App app{"dnfkitd: real-time EEG noise cancellation daemon (Attys, a replayed file or an LSL stream -> DNF -> TCP, BDF+, LSL)"};
  std::string config;
  bool check = false;
  app.add_flag_callback(
         "--list-keys",
         [] {
           for (const auto& key : dnfkit::daemon::config_keys()) std::printf("%s\n", key.c_str());
           throw CLI::Success();
         },
         "Print every key a configuration may hold (table.key), and exit")
      ->trigger_on_parse();
  app.add_option("--config", config, "TOML configuration (see daemon/example.toml)")->required()->check(CLI::ExistingFile);
  app.add_flag("--check", check, "Check the configuration and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // 0: --help, --list-keys
    return code == 0 ? 0 : 2;
  }
  try {
    dnfkit::daemon::prepare_process();
    // A bad DNFKIT_ISA is an error now, not at the first frame.
    (void)dnfkit::dnf::kernels::active_isa();
    return dnfkit::daemon::run(config, check);
  } catch (const dnfkit::daemon::ConfigurationError& e) {
    std::cerr << "dnfkitd: error: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dnfkitd: error: " << e.what() << '\n';
    return 1;
  }
}
