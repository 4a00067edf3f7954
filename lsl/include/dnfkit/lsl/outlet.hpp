#pragma once
// A Lab Streaming Layer outlet that liblsl 1.16 inlets (LabRecorder,
// OpenViBE, MNE-LSL, BCI2000, ...) resolve, read and time-synchronise with,
// written from the protocol (../shared/docs/lsl.md), not from liblsl.
//
// It serves, on one Boost.Asio thread of its own:
//  - discovery: a UDP responder on [ports] MulticastPort (16571) answering
//    resolver queries (query.hpp's subset, evaluated on the full
//    document, desc included) with the shortinfo. A unicast query reaches
//    only one of the sockets bound there, so each responder answers for
//    every outlet of the process bound there too (dnfkitd's data and
//    markers outlets are found without KnownPeers); an outlet answers one
//    query of one resolver once within 100 ms, however many of its sockets
//    got a copy;
//  - a UDP service socket on a port of BasePort.. (answering queries too,
//    which is how KnownPeers find every outlet of a host, and LSL:timedata,
//    so that inlets' time_correction() works);
//  - a TCP port of BasePort..: LSL:fullinfo, LSL:shortinfo, and the data
//    feed of protocol 1.10 (LSL:streamfeed/110 with the two test
//    patterns; protocol 1.00 is refused with "505 Version not supported").
//
// Loopback only (the default, as dnfkitd's TCP stream): every socket is
// bound to 127.0.0.1, so only programs on this machine find the outlet
// (queries to 127.0.0.1:16571 or to the KnownPeers' ports) and connect to
// it; no multicast group is joined. With loopback_only = false the sockets
// bind the wildcard address (the responder ListenAddress when set) and the
// responder joins the scope's multicast groups (AddressesOverride's when
// set) on the configured Interfaces, or on the default one: the outlet is
// then visible to the whole scope. LSL has no authentication; that is the
// user's explicit choice.
//
// push() copies the sample into a ring shared by all inlets and wakes the
// server thread: it never waits for an inlet and does not allocate. Each
// inlet reads the ring from where it joined (no history, as liblsl), and an
// inlet that falls behind by more than its bound (the smaller of its
// Max-Buffer-Length and buffer_seconds) loses its oldest samples (counted);
// one that takes no byte for stuck_inlet_seconds is disconnected. A peer
// that sends anything malformed loses its own connection or datagram only.
//
// A feed that asks for a zero buffer gets the header and is closed: it
// would hold a slot and take nothing.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dnfkit/lsl/config.hpp"
#include "dnfkit/lsl/stream_info.hpp"

namespace dnfkit::lsl {

/// One channel's entry of desc/channels: label, unit, type, and free-form
/// elements appended inside <channel> (e.g. the DNF settings that clean it).
struct LslChannel {
  std::string label;
  std::string unit;  ///< as LSL writes units: "microvolts", "volts", ...
  std::string type;  ///< "EEG", "EMG", "Trigger", ...
  std::vector<lsl::XmlNode> extra;
};

struct LslOutletConfig {
  std::string name = "dnfkit";
  std::string type = "EEG";
  /// float32 or double64 for signals, string for markers.
  lsl::ChannelFormat channel_format = lsl::ChannelFormat::double64;
  double nominal_srate = 0;  ///< Hz; 0: irregular (markers)
  /// Stable across restarts of the program: inlets recover a lost stream by
  /// it. Empty: liblsl inlets cannot recover the stream.
  std::string source_id;
  /// Their number is the channel count (at least 1).
  std::vector<LslChannel> channels;
  /// Children of <desc> after <channels> (manufacturer, settings, ...).
  std::vector<lsl::XmlNode> desc;
  /// Ports and SessionID (load_lsl_config() reads liblsl's file).
  LslConfig lsl;
  bool loopback_only = true;
  /// The most samples an inlet may fall behind before it loses the oldest:
  /// this many seconds at the nominal rate (irregular streams: 1024 samples).
  double buffer_seconds = 10.0;
  /// An inlet that takes no byte for this long is disconnected.
  double stuck_inlet_seconds = 5.0;
  /// The kernel's send buffer per inlet: about this many seconds of
  /// samples (at least 64 KiB, at most 4 MiB), so that the outlet's own
  /// bound, not the kernel's buffers, decides what an inlet may lag.
  double send_buffer_seconds = 0.1;
  /// Feeds at once. LSL inlets send nothing after their request, so a peer
  /// that never reads cannot be told from a slow one for seconds (the
  /// kernel's buffers take its samples): the slots are many and cheap, so
  /// that hundreds of such peers leave room for real inlets.
  std::size_t max_inlets = 512;
  /// A connection must complete its request within this time.
  double request_seconds = 5.0;
  /// String outlets: the most bytes of one sample's strings; a longer
  /// marker is cut at a UTF-8 character boundary (and counted).
  std::size_t max_string_bytes = 4096;
  std::string hostname;  ///< empty: gethostname()
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
  /// A "Markers" stream: one string channel, irregular rate.
  static LslOutletConfig markers(std::string name, std::string source_id);
};

struct LslInletStats {
  std::string peer;  ///< address:port
  std::uint64_t sent = 0;     ///< samples written
  std::uint64_t dropped = 0;  ///< oldest samples skipped because it fell behind
  std::uint64_t queued = 0;   ///< samples pushed and not yet written to it
};

struct LslOutletCounters {
  std::uint64_t pushed = 0;
  std::uint64_t queries_answered = 0;
  std::uint64_t time_probes_answered = 0;
  std::uint64_t datagrams_rejected = 0;  ///< malformed datagrams, unparsable queries
  std::uint64_t requests_rejected = 0;   ///< malformed or refused TCP requests, timeouts
  std::uint64_t inlets_connected = 0;    ///< feeds started, over the outlet's life
  std::uint64_t inlets_disconnected = 0; ///< stuck inlets closed
  std::uint64_t inlets_refused = 0;      ///< for want of a slot (max_inlets)
  /// Feeds that asked for no data (Max-Buffer-Length 0): given the header and closed.
  std::uint64_t zero_buffer_feeds_closed = 0;
  std::uint64_t samples_dropped = 0;     ///< over all inlets
  std::uint64_t markers_truncated = 0;
};

class LslOutlet {
 public:
  /// Builds the stream info, binds the sockets and starts serving. Throws
  /// std::invalid_argument for a bad configuration, std::runtime_error when
  /// a socket cannot be bound (naming the port).
  explicit LslOutlet(LslOutletConfig config);
  ~LslOutlet();
  LslOutlet(const LslOutlet&) = delete;
  LslOutlet& operator=(const LslOutlet&) = delete;

  /// One sample of a numeric stream (one value per channel), stamped
  /// `timestamp` on lsl::local_clock() (CLOCK_MONOTONIC seconds; 0: now).
  /// One thread at a time; never blocks, never allocates. Throws
  /// std::invalid_argument when the size is not the channel count or the
  /// outlet carries strings.
  void push(std::span<const double> frame, double timestamp = 0.0);
  /// One sample of a string stream (one string per channel).
  void push(std::span<const std::string_view> strings, double timestamp = 0.0);
  /// One marker of a one-channel string stream.
  void push_marker(std::string_view marker, double timestamp = 0.0);

  /// The fullinfo as inlets get it (uid, created_at, ports filled in).
  [[nodiscard]] const lsl::StreamInfo& info() const noexcept;
  [[nodiscard]] std::uint16_t data_port() const noexcept;
  [[nodiscard]] std::uint16_t service_port() const noexcept;
  /// The inlets connected now (any thread).
  [[nodiscard]] std::vector<LslInletStats> inlets() const;
  [[nodiscard]] LslOutletCounters counters() const;

  struct Impl;
  struct Registry;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace dnfkit::lsl
