// Writes the seed corpora: OUT/<target>/<seed>, small files made here, most
// of them by the project's own writers (so they follow the formats as they
// change), a few by hand where the point is a variant the writers never
// produce (CR-only lines, a version-1 DNF, a bad key). Nothing is copied
// from recordings. Usage: dnfkit_fuzz_seeds OUT

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "dnfkit/closed_loop/controller.hpp"
#include "dnfkit/dnf/deep_neuronal_filter.hpp"
#include "dnfkit/io/attys_protocol.hpp"
#include "dnfkit/lsl/protocol.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/pipeline/chain.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dnfkit;

fs::path out_dir;

void write(const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(out_dir / target);
  std::ofstream(out_dir / target / name, std::ios::binary) << bytes;
}

std::string read(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <class Saved>
std::string saved(const Saved& object) {
  std::ostringstream out;
  object.save(out);
  return out.str();
}

// Two channels of a few seconds at `fs` (an integer, as EDF needs), with
// two events.
io::Recording small_recording(double fs, std::size_t samples) {
  io::Recording r;
  r.fs = fs;
  r.labels = {"inner", "outer"};
  r.channels.assign(2, std::vector<double>(samples));
  for (std::size_t i = 0; i < samples; ++i) {
    const double t = static_cast<double>(i) / fs;
    r.channels[0][i] = 20e-6 * std::sin(2 * std::numbers::pi * 3 * t);
    r.channels[1][i] = 5e-6 * std::cos(2 * std::numbers::pi * 7 * t);
  }
  r.events = {{3, "trigger"}, {samples / 2, "T1"}};
  return r;
}

// A small XDF session by hand (dnfkit writes no XDF): an EEG stream of two
// double64 channels, stamped and unstamped samples, a clock offset, and a
// marker stream with one marker.
std::string small_xdf() {
  const auto le = [](std::uint64_t v, std::size_t n) {
    std::string b;
    for (std::size_t i = 0; i < n; ++i) b += static_cast<char>((v >> (8 * i)) & 0xff);
    return b;
  };
  const auto f64 = [&](double v) {
    std::uint64_t u = 0;
    std::memcpy(&u, &v, 8);
    return le(u, 8);
  };
  const auto chunk = [&](std::uint16_t tag, const std::string& content) {
    const std::string body = le(tag, 2) + content;
    return std::string(1, '\x04') + le(body.size(), 4) + body;
  };
  const auto header = [](const char* name, const char* type, int channels, const char* rate, const char* format) {
    return std::string("<?xml version=\"1.0\"?><info><name>") + name + "</name><type>" + type + "</type><channel_count>" +
           std::to_string(channels) + "</channel_count><nominal_srate>" + rate + "</nominal_srate><channel_format>" + format +
           "</channel_format><uid>u</uid><desc><channels><channel><label>Cz</label><unit>microvolts</unit></channel>"
           "<channel><label>Ring</label><unit>microvolts</unit></channel></channels></desc></info>";
  };
  std::string x = "XDF:" + chunk(1, "<?xml version=\"1.0\"?><info><version>1.0</version></info>");
  x += chunk(2, le(1, 4) + header("amp", "EEG", 2, "100", "double64"));
  x += chunk(2, le(2, 4) + header("markers", "Markers", 1, "0", "string"));
  std::string samples = le(1, 4) + std::string(1, '\x01') + std::string(1, '\x04');
  for (int k = 0; k < 4; ++k) {
    samples += k % 2 == 0 ? std::string(1, '\x08') + f64(10.0 + k * 0.01) : std::string(1, '\x00');
    samples += f64(1.5 * k) + f64(-2.0 * k);
  }
  x += chunk(3, samples);
  x += chunk(4, le(1, 4) + f64(10.0) + f64(0.25));
  x += chunk(3, le(2, 4) + std::string(1, '\x01') + std::string(1, '\x01') + std::string(1, '\x08') + f64(10.02) +
                    std::string(1, '\x01') + std::string(1, '\x06') + "target");
  return x;
}

// What the project's writer makes of `r` in the format of `extension`.
std::string written(const io::Recording& r, const std::string& extension) {
  const auto file = out_dir / ("scratch" + extension);
  io::write_recording(file, r);
  std::string bytes = read(file);
  fs::remove(file);
  return bytes;
}

void recordings() {
  const auto r = small_recording(16, 48);
  write("edf", "edfplus.edf", written(r, ".edf"));
  {
    // The three files of a BrainVision recording, as fuzz_brainvision splits them.
    const auto header = out_dir / "scratch.vhdr";
    io::write_recording(header, r);
    auto markers = header, data = header;
    markers.replace_extension(".vmrk");
    data.replace_extension(".eeg");
    write("brainvision", "float32.bv", read(header) + '\0' + read(markers) + '\0' + read(data));
    write("xdf", "session.xdf", small_xdf());
    for (const auto& f : {header, markers, data}) fs::remove(f);
  }
  write("edf", "bdfplus.bdf", written(r, ".bdf"));
  write("sndfile", "double.wav", written(r, ".wav"));
  write("sndfile", "pcm24.flac", written(r, ".flac"));
  write("table", "written.tsv", written(small_recording(16, 8), ".tsv"));
  write("table", "dataset.tsv", "# sample inner outer trigger\n0\t1.5e-5\t-2e-6\t0\n1\t1.4e-5\t-1e-6\t1\n2\t1.3e-5\t0\t0\n");
  write("table", "crlf.csv", "sample,inner,outer\r\n0,1,2\r\n1,3,4\r\n2,,6\r\n");
  write("table", "cr_only.txt", "% Attys-scope\r0.0 1 2 3\r0.004 4 5 6\r0.008 +7 -8e-3 nan\r");
  write("table", "ragged.tsv", "a\tb\n1\t2\n3\n");
}

// Settings bytes as fuzz_attys_line reads them, then the link's lines.
std::string attys_link(std::uint8_t settings, bool high_speed) {
  std::string link(1, static_cast<char>(settings));
  link += '\0';  // gain 2 x6, accelerometer 2 g
  link += "OK\r\n";
  for (std::uint8_t n = 0; n < 6; ++n) {
    io::attys::FrameFields f;
    f.ch1a = 0x800000u + 4096u * n;
    f.ch2a = 0x7ff000u - 512u * n;
    f.timestamp = static_cast<std::uint8_t>(n == 4 ? 9 : n);  // a drop of four
    f.gpio = static_cast<std::uint8_t>(n % 4);
    link += io::attys::base64_line(io::attys::pack_frame(f, high_speed));
    if (n == 2) link += io::attys::text_line(f);
  }
  link += "AAAAAAAAAAAAAAAAAAAAAAAAAAA=\n";  // a frame without its CR
  link += "garbage\r\n";
  return link;
}

void attys() {
  write("attys_line", "standard_250hz", attys_link(0x05, false));  // 250 Hz, gain1 index 1
  write("attys_line", "highspeed_500hz", attys_link(0x06, true));
}

void chain_files() {
  pipeline::ChainSettings small;  // a few weights: short seeds
  small.set("dnf.taps", std::uint64_t{4}, "seed");
  small.set("dnf.layers", std::uint64_t{2}, "seed");
  const auto config = small.resolve(125.0);
  std::ostringstream defaults;
  defaults << toml::toml_formatter(pipeline::chain_table(config));
  write("chain_config", "every_key.toml", defaults.str());
  write("chain_config", "readme.toml",
        "[input]\nfs = 250.0\nsignal_column = 2\n[dnf]\ntaps = 50\nactivation = \"tanh\"\n"
        "[prefilter]\nmains = 50.0\n[baselines]\nlms = true\nlms_step = 2e-4\n");
  write("chain_config", "channels.toml",
        "[source]\ntype = \"attys\"\n[[channel]]\nlabel = \"Cz\"\n[channel.dnf]\ntaps = 20\n"
        "[[channel]]\nlabel = \"Pz\"\n[channel.prefilter]\nenabled = false\n[dnf]\nlayers = 2\nfloat = true\n");
  write("chain_config", "wrong_type.toml", "[dnf]\nnormalise = 3\n");

  pipeline::Chain chain(config);
  std::vector<double> signal(300), reference(300), trigger(300, 0.0);
  for (std::size_t i = 0; i < signal.size(); ++i) {
    reference[i] = std::sin(0.3 * static_cast<double>(i));
    signal[i] = 0.1 * std::sin(0.05 * static_cast<double>(i)) + 0.5 * reference[i];
  }
  (void)chain.run(signal, reference, trigger);
  const auto file = out_dir / "scratch.toml";
  chain.save(file);
  write("chain_load", "trained.toml", read(file));
  small.set("dnf.float", true, "seed");
  small.set("baselines.nlms", true, "seed");
  pipeline::Chain(small.resolve(125.0)).save(file);
  write("chain_load", "float_nlms.toml", read(file));
  fs::remove(file);
}

void daemon_configs() {
  const std::string channel = "[[channel]]\nlabel = \"Cz\"\nsignal = \"ch1\"\nreference = \"ch2\"\n";
  write("daemon_config", "attys.toml",
        "[source]\ntype = \"attys\"\ndevice = \"/dev/null\"\nrate = 250\nbridge_seconds = 0.5\ngain = [1, 1]\naccel_range = 3\n" + channel +
            "[channel.dnf]\ntaps = 20\n[dnf]\nlearning_rate = 0.01\n[prefilter]\nmains = 50.0\n"
            "[stream]\naddress = \"127.0.0.1\"\nport = 5555\nmetadata_port = 5556\ncounter = true\ntrigger = \"din\"\n"
            "max_clients = 4\nqueue_seconds = 2.0\nslow_client = \"disconnect\"\nstuck_client_seconds = 10.0\n");
  // The fuzz target's scratch file is "input.toml": a replay of itself
  // exists, and so does the folder of a relative recording.
  write("daemon_config", "replay.toml",
        "[source]\ntype = \"replay\"\nfile = \"input.toml\"\nfs = 250\nreal_time = false\nloop = true\n" + channel +
            "[stream]\naddress = \"0.0.0.0\"\ntoken = \"0123456789abcdef\"\nid = \"seed\"\n[record]\nfile = \"rec.bdf\"\n");
}

void weight_files() {
  dnf::NetworkConfig net{.inputs = 3, .layers = {{2, dnf::Activation::tanh}, {1, dnf::Activation::linear}}, .bias = true};
  write("network_load", "bias.txt", saved(dnf::Network(net)));
  net.bias = false;
  net.layers = {{1, dnf::Activation::relu}};
  write("network_load", "one_layer.txt", saved(dnf::BasicNetwork<float>(net)));

  const dnf::DnfConfig dnf{.taps = 4, .layers = 2, .warmup = 2, .burst_exponent = 3.0, .linear_rate = 0.1};
  dnf::DeepNeuronalFilter filter(dnf);
  for (int i = 0; i < 50; ++i) (void)filter.filter(std::sin(0.1 * i), std::cos(0.3 * i));
  const std::string v2 = saved(filter);
  write("dnf_load", "trained_v2.txt", v2);
  write("dnf_load", "float_v2.txt", saved(dnf::DeepNeuronalFilterFloat(dnf::DnfConfig{.taps = 3, .layers = 1})));
  // Format 1: the same without adaptation mode control and the linear path.
  std::istringstream lines(saved(dnf::DeepNeuronalFilter(dnf::DnfConfig{.taps = 3, .layers = 2})));
  std::string v1, line;
  for (bool first = true; std::getline(lines, line); first = false) {
    if (first) line = "dnfkit-dnf 1";
    if (line.rfind("burst_", 0) == 0 || line.rfind("linear", 0) == 0) continue;
    v1 += line + "\n";
  }
  write("dnf_load", "format_v1.txt", v1);

  for (const auto learner : {closed_loop::Learner::cldl, closed_loop::Learner::ico, closed_loop::Learner::fcl}) {
    closed_loop::ControllerConfig c{.predictors = 2, .filter_bank = {.filters = 2}, .hidden = {2}, .outputs = 2, .learner = learner};
    closed_loop::ClosedLoopController controller(c);
    const std::vector<double> predictors{0.1, -0.2};
    for (int i = 0; i < 20; ++i) (void)controller.step(predictors, std::sin(0.2 * i));
    write("controller_load", closed_loop::to_string(learner) + ".txt", saved(controller));
  }
}

void requests() {
  write("metadata_request", "metadata", "\n{\"request\": \"metadata\"}\n{\"request\": \"status\"}\n");
  write("metadata_request", "token",
        "\x01" "0123456789abcdef\r\n{\"request\": \"status\", \"token\": \"0123456789abcdef\"}\n{\"request\": \"metadata\"}\n");
  write("metadata_request", "refused", "\x01{\"request\": \"metadata\", \"token\": 5}\n");
  write("metadata_request", "unknown", "\x02{\"request\": \"st\\u00e4tus\", \"extra\": [1, 2.5e3, null, true, {}]}\n");
}

// Lab Streaming Layer: what liblsl's resolvers, inlets and outlets send,
// made by dnfkit's own writers of the protocol.
lsl::StreamInfo lsl_info(lsl::ChannelFormat format, std::uint32_t channels) {
  lsl::StreamInfo info;
  info.name = "dnfkit";
  info.type = "EEG";
  info.channel_count = channels;
  info.channel_format = format;
  info.source_id = "dnfkitd-lab1";
  info.nominal_srate = 250;
  info.created_at = 12.5;
  info.uid = "0b0e0c1a-0000-4000-8000-000000000001";
  info.session_id = "default";
  info.hostname = "lab1";
  info.v4data_port = 16573;
  info.v4service_port = 16572;
  auto& list = info.desc.add("channels");
  for (std::uint32_t c = 0; c < channels; ++c) {
    auto& ch = list.add("channel");
    ch.add("label", "ch" + std::to_string(c + 1));
    ch.add("unit", "microvolts");
    ch.add("dnf").add("taps", "50");
  }
  info.desc.add("manufacturer", "dnfkit & <co>");
  return info;
}

void lsl_seeds() {
  using namespace dnfkit::lsl;
  write("lsl_query", "resolve_all", "session_id='default'");
  write("lsl_query", "byprop", "session_id='default' and type='EEG'");
  write("lsl_query", "recovery", "channel_count='2' and name='dnfkit' and type='EEG' and source_id='dnfkitd-lab1' and channel_format='double64'");
  write("lsl_query", "functions", "(starts-with(name, 'dnf') or contains(type, \"E\")) and not(count(desc/channels/channel) != 2) and nominal_srate >= 250.5");
  write("lsl_query", "desc", "desc/channels/channel/dnf/taps='50' and /info/desc/manufacturer and string-length(uid) > 1");

  const auto info = lsl_info(ChannelFormat::double64, 2);
  const std::string request = feed_request_text(info, 90000, 0);
  write("lsl_request", "feed", "\x07" + request);
  write("lsl_request", "feed_bytewise", "\x00" + request);
  write("lsl_request", "fullinfo", "\x3f" "LSL:fullinfo\r\n");
  write("lsl_request", "shortinfo_tcp", "\x05" "LSL:shortinfo\r\nname='dnfkit'\r\n");
  write("lsl_request", "feed_100", "\x05" "LSL:streamfeed\r\n360 0\r\n");
  write("lsl_request", "query_datagram", "\x01" + shortinfo_query_datagram("session_id='default'", 16580, "12345678901234"));
  write("lsl_request", "time_probe", "\x01" + time_probe_datagram(4711, 1234.567890123457));
  write("lsl_request", "response", "\x09" + answer_feed_request(parse_feed_request(request), info).head);
  write("lsl_request", "refusal", "\x09" "LSL/110 404 Not found");
  write("lsl_request", "time_reply", "\x01" " 4711 1234.567890123457 2947.658831816 2947.65888831");

  const auto samples_of = [&](ChannelFormat format, std::uint32_t channels, std::uint8_t piece) {
    std::string seed{static_cast<char>(static_cast<int>(format)), static_cast<char>(channels), static_cast<char>(piece)};
    const auto patterns = test_pattern_bytes(format, channels);
    seed.append(patterns.begin(), patterns.end());
    if (format != ChannelFormat::string) {
      std::vector<std::uint8_t> sample(numeric_sample_bytes(format, channels));
      std::vector<double> values(channels, -1.5);
      encode_numeric_sample(format, 100.25, values, sample.data());
      seed.append(sample.begin(), sample.end());
      seed += static_cast<char>(kTagDeduced);
      seed.append(sample.begin() + 9, sample.end());
    } else {
      std::vector<std::uint8_t> sample;
      const std::vector<std::string_view> markers(channels, "gap 12 samples (EOF), bridged");
      append_string_sample(sample, 7.0, markers);
      seed.append(sample.begin(), sample.end());
    }
    return seed;
  };
  write("lsl_samples", "double64", samples_of(ChannelFormat::double64, 4, 7));
  write("lsl_samples", "float32", samples_of(ChannelFormat::float32, 3, 1));
  write("lsl_samples", "int16", samples_of(ChannelFormat::int16, 5, 13));
  write("lsl_samples", "strings", samples_of(ChannelFormat::string, 2, 5));

  write("lsl_stream_info", "fullinfo", info_xml(info, true));
  write("lsl_stream_info", "shortinfo", info_xml(lsl_info(ChannelFormat::string, 1), false));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT\n", argv[0]);
    return 2;
  }
  out_dir = argv[1];
  fs::create_directories(out_dir);
  recordings();
  attys();
  chain_files();
  daemon_configs();
  weight_files();
  requests();
  lsl_seeds();
  return 0;
}
