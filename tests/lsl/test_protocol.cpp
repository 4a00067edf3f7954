// Lab Streaming Layer without sockets: the XML, the stream info, the query
// subset, the configuration file, the datagrams, requests and responses,
// the test patterns and the sample format (../shared/docs/lsl.md).

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "dnfkit/lsl/config.hpp"
#include "dnfkit/lsl/protocol.hpp"
#include "dnfkit/lsl/query.hpp"
#include "dnfkit/lsl/stream_info.hpp"

using namespace dnfkit::io;
using namespace dnfkit::lsl;

namespace {

StreamInfo example_info() {
  StreamInfo info;
  info.name = "dnfkit";
  info.type = "EEG";
  info.channel_count = 2;
  info.channel_format = ChannelFormat::double64;
  info.source_id = "dnfkitd-lab1";
  info.nominal_srate = 250;
  info.created_at = 1234.5;
  info.uid = "0b0e0c1a-0000-4000-8000-000000000001";
  info.session_id = "default";
  info.hostname = "lab1";
  info.v4data_port = 16573;
  info.v4service_port = 16572;
  XmlNode& channels = info.desc.add("channels");
  for (const char* label : {"Cz", "Pz"}) {
    XmlNode& c = channels.add("channel");
    c.add("label", label);
    c.add("unit", "microvolts");
    c.add("type", "EEG");
  }
  info.desc.add("manufacturer", "dnfkit & co <test>");
  return info;
}

bool query(std::string_view q, const StreamInfo& info = example_info()) {
  return Query::parse(q).matches(info_tree(info, true));
}

std::string error_of(auto&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// XML --------------------------------------------------------------------------

TEST(LslXml, WritesLiblslLayoutAndReadsItBack) {
  const auto info = example_info();
  const auto text = info_xml(info, true);
  EXPECT_TRUE(text.starts_with("<?xml version=\"1.0\"?>\n<info>\n\t<name>dnfkit</name>\n\t<type>EEG</type>\n"));
  EXPECT_NE(text.find("\t<nominal_srate>250.0000000000000</nominal_srate>\n"), std::string::npos);
  EXPECT_NE(text.find("\t<version>1.100000000000000</version>\n"), std::string::npos);
  EXPECT_NE(text.find("\t<v4address />\n"), std::string::npos);
  EXPECT_NE(text.find("<manufacturer>dnfkit &amp; co &lt;test&gt;</manufacturer>"), std::string::npos);
  const auto back = parse_stream_info(text);
  EXPECT_EQ(back.name, "dnfkit");
  EXPECT_EQ(back.channel_count, 2u);
  EXPECT_EQ(back.nominal_srate, 250.0);
  EXPECT_EQ(back.created_at, 1234.5);
  EXPECT_EQ(back.v4data_port, 16573);
  EXPECT_EQ(back.channel_labels(), (std::vector<std::string>{"Cz", "Pz"}));
  EXPECT_EQ(back.channel_field("unit"), (std::vector<std::string>{"microvolts", "microvolts"}));
  EXPECT_EQ(back.desc.child_text("manufacturer"), "dnfkit & co <test>");
  // The shortinfo: the same fields, an empty desc.
  const auto short_info = parse_stream_info(info_xml(info, false));
  EXPECT_TRUE(short_info.channel_labels().empty());
  EXPECT_EQ(short_info.uid, info.uid);
}

TEST(LslXml, ReadsEntitiesCdataCommentsAndAttributes) {
  const auto root = parse_xml(
      "\xEF\xBB\xBF<?xml version='1.0' encoding='UTF-8'?><!-- c --><a x='1' y=\"&lt;2\">t&#65;&#x42;&amp;<![CDATA[<raw>]]>"
      "<b/><?pi x?><c>\n  </c><!-- inner --></a>\n");
  EXPECT_EQ(root.name, "a");
  ASSERT_EQ(root.attributes.size(), 2u);
  EXPECT_EQ(root.attributes[1].second, "<2");
  EXPECT_EQ(root.own_text(), "tAB&<raw>");
  ASSERT_NE(root.child("c"), nullptr);
  EXPECT_TRUE(root.child("c")->children.empty());  // whitespace-only text dropped, as pugixml
  EXPECT_EQ(parse_xml("<a>\xce\xbc&#956;</a>").own_text(), "\xce\xbc\xce\xbc");
}

TEST(LslXml, RefusesMalformedAndHostileDocuments) {
  for (const char* bad : {"", "text", "<a>", "<a></b>", "<a x=1/>", "<a x='1'y='2'/>", "<a>&unknown;</a>", "<a>&#0;</a>",
                          "<a>&#xD800;</a>", "<a/><b/>", "<a/>trailing", "<!DOCTYPE a [<!ENTITY e 'x'>]><a>&e;</a>",
                          "<a><!-- open</a>", "<a><![CDATA[open</a>", "<a x='<'/>"}) {
    EXPECT_THROW(parse_xml(bad), std::runtime_error) << bad;
  }
  std::string deep;
  for (int i = 0; i < 40; ++i) deep += "<a>";
  EXPECT_NE(error_of([&] { parse_xml(deep); }).find("nested deeper than 32"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_xml("<a/>", {.max_bytes = 3}); }).find("exceeds the limit"), std::string::npos);
  std::string wide = "<a>";
  for (int i = 0; i < 20; ++i) wide += "<b/>";
  EXPECT_NE(error_of([&] { parse_xml(wide + "</a>", {.max_nodes = 10}); }).find("more than 10 nodes"), std::string::npos);
  EXPECT_NE(error_of([] { parse_xml("<a>\n\n<b></c></a>"); }).find("XML line 3"), std::string::npos);
}

TEST(LslXml, StreamInfoChecksAsLiblslDoes) {
  const auto good = info_xml(example_info(), false);
  const auto with = [&](const std::string& from, const std::string& to) {
    auto s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  EXPECT_NE(error_of([&] { parse_stream_info(with("<name>dnfkit</name>", "<name />")); }).find("no name"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_stream_info(with("double64", "complex")); }).find("unknown channel_format 'complex'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_stream_info(with("<channel_count>2", "<channel_count>x")); }).find("channel_count"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_stream_info(with("<channel_count>2", "<channel_count>70000")); }).find("exceeds 65536"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_stream_info(with(">16573<", ">65536<")); }).find("v4data_port"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_stream_info(with("<v6service_port>0</v6service_port>", "")); }).find("no <v6service_port>"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_stream_info(with("<version>1.100000000000000", "<version>0.001")); }).find("version"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_stream_info(with("<uid>0b0e0c1a-0000-4000-8000-000000000001</uid>", "<uid />")); })
                .find("no uid"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_stream_info("<stream/>"); }).find("not <info>"), std::string::npos);
  // An irregular stream is valid; a trailing word after an integer port is liblsl's leniency.
  EXPECT_EQ(parse_stream_info(with("250.0000000000000", "0.000000000000000")).nominal_srate, 0.0);
  EXPECT_EQ(parse_stream_info(with(">16573<", ">16573 tcp<")).v4data_port, 16573);
}

// Queries ----------------------------------------------------------------------

TEST(LslQuery, EvaluatesWhatLiblslResolversSend) {
  EXPECT_TRUE(query(""));
  EXPECT_TRUE(query("session_id='default'"));
  EXPECT_TRUE(query("session_id='default' and name='dnfkit'"));
  EXPECT_TRUE(query("session_id='default' and type='EEG'"));
  EXPECT_FALSE(query("session_id='default' and type='Markers'"));
  EXPECT_TRUE(query("channel_count='2' and name='dnfkit' and type='EEG' and source_id='dnfkitd-lab1' and channel_format='double64'"));
  EXPECT_FALSE(query("channel_count='3' and name='dnfkit'"));
  EXPECT_TRUE(query("source_id=\"dnfkitd-lab1\""));
  EXPECT_FALSE(query("session_id='lab2'"));
}

TEST(LslQuery, XPathComparisonRules) {
  // Text against a literal: exact; against a number: numerically.
  EXPECT_FALSE(query("nominal_srate='250'"));
  EXPECT_TRUE(query("nominal_srate='250.0000000000000'"));
  EXPECT_TRUE(query("nominal_srate=250"));
  EXPECT_TRUE(query("nominal_srate>=250 and nominal_srate<251 and channel_count>1"));
  EXPECT_TRUE(query("channel_count=2"));
  EXPECT_FALSE(query("channel_count!=2"));
  // A node set: any element matches; a missing element compares false both ways.
  EXPECT_TRUE(query("desc/channels/channel/label='Pz'"));
  EXPECT_TRUE(query("desc/channels/channel/label!='Pz'"));  // Cz differs
  EXPECT_FALSE(query("missing='x'"));
  EXPECT_FALSE(query("missing!='x'"));
  EXPECT_TRUE(query("not(missing)"));
  EXPECT_TRUE(query("desc/manufacturer"));
  EXPECT_TRUE(query("/info/name='dnfkit'"));
  EXPECT_TRUE(query("./type='EEG'"));
  EXPECT_TRUE(query("(type='EEG' or type='EMG') and not(name='other')"));
  EXPECT_TRUE(query("name='x' or name='y' or hostname='lab1'"));
  EXPECT_TRUE(query("starts-with(name, 'dnf') and contains(source_id, 'lab') and not(contains(name, 'z'))"));
  EXPECT_TRUE(query("count(desc/channels/channel)=2 and string-length(name)=6"));
  EXPECT_TRUE(query("string(channel_count)='2' and number(channel_count)=2"));
  EXPECT_TRUE(query("true() and not(false())"));
  EXPECT_TRUE(query("  name = 'dnfkit'  "));
  EXPECT_TRUE(query("-1 < 0"));
}

TEST(LslQuery, OutsideTheSubsetIsAnErrorNamingTheColumn) {
  for (const char* bad : {"name=", "name='x", "(name='x'", "name='x')", "desc//label='x'", "channel[1]='x'", "@uid='x'",
                          "frob(name)", "not()", "starts-with(name)", "count('x')", "name = = 'x'", "name and", "1 + 2",
                          "name='x' $"}) {
    EXPECT_THROW(Query::parse(bad), std::invalid_argument) << bad;
  }
  EXPECT_EQ(error_of([] { Query::parse("name='x' and frob(1)"); }), "query: at column 18: unknown function frob()");
  std::string nested;
  for (int i = 0; i < 70; ++i) nested += "(";
  EXPECT_NE(error_of([&] { Query::parse(nested + "name='x'"); }).find("nested deeper than 64"), std::string::npos);
  EXPECT_NE(error_of([] { Query::parse(std::string(9000, ' ')); }).find("more than the 8192 accepted"), std::string::npos);
  // A long flat chain is fine (evaluated without recursion per term).
  std::string chain = "name='dnfkit'";
  for (int i = 0; i < 500; ++i) chain += " and type='EEG'";
  EXPECT_TRUE(query(chain));
}

TEST(LslQuery, LiteralsQuoteWhatTheyCan) {
  EXPECT_EQ(query_literal("abc"), "'abc'");
  EXPECT_EQ(query_literal("it's"), "\"it's\"");
  EXPECT_EQ(query_literal("both ' and \""), "");
  auto info = example_info();
  info.name = "it's";
  EXPECT_TRUE(query("name=" + query_literal(info.name), info));
}

// Configuration ----------------------------------------------------------------

TEST(LslConfig, ReadsTheKeysThatDecideDiscovery) {
  const auto c = parse_lsl_config(
      "; the tests' loopback file\n[ports]\nMulticastPort = 26571\nBasePort = 26572\nPortRange = 8\nAllowRandomPorts = false\n"
      "IPv6 = disable\n[multicast]\nResolveScope = machine\nAddressesOverride = {127.0.0.1, ::1}\nInterfaces = {127.0.0.1}\n"
      "TTLOverride = 3\n[lab]\nKnownPeers = {127.0.0.1, lab2.local}\nSessionID = exp7\n[tuning]\nUseProtocolVersion = 110\n"
      "[unknown]\nanything = goes\n",
      "test.cfg");
  EXPECT_EQ(c.multicast_port, 26571);
  EXPECT_EQ(c.base_port, 26572);
  EXPECT_EQ(c.port_range, 8);
  EXPECT_FALSE(c.allow_random_ports);
  EXPECT_EQ(c.scope, LslScope::machine);
  EXPECT_EQ(c.addresses_override, std::vector<std::string>{"127.0.0.1"});  // IPv6 dropped
  EXPECT_EQ(c.known_peers, (std::vector<std::string>{"127.0.0.1", "lab2.local"}));
  EXPECT_EQ(c.session_id, "exp7");
  EXPECT_EQ(c.multicast_ttl(), 3);
  EXPECT_EQ(c.discovery_addresses(), std::vector<std::string>{"127.0.0.1"});
}

TEST(LslConfig, ScopesIncludeTheNarrowerOnes) {
  LslConfig c;
  EXPECT_EQ(c.discovery_addresses(),
            (std::vector<std::string>{"127.0.0.1", "255.255.255.255", "224.0.0.1", "224.0.0.183", "239.255.172.215"}));
  EXPECT_EQ(c.multicast_ttl(), 24);
  c.scope = LslScope::link;
  EXPECT_EQ(c.discovery_addresses().size(), 4u);
  EXPECT_EQ(c.multicast_ttl(), 1);
  c.scope = LslScope::machine;
  EXPECT_EQ(c.discovery_addresses(), std::vector<std::string>{"127.0.0.1"});
  EXPECT_EQ(c.multicast_ttl(), 0);
}

TEST(LslConfig, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of([] { parse_lsl_config("[ports]\nBasePort = 7\nBasePort = 8\n", "f.cfg"); }), "f.cfg:3: ports.BasePort is set twice");
  EXPECT_EQ(error_of([] { parse_lsl_config("[multicast]\nResolveScope = galaxy\n", "f.cfg"); }),
            "f.cfg:2: multicast.ResolveScope: expected machine, link, site, organization or global, got 'galaxy'");
  EXPECT_EQ(error_of([] { parse_lsl_config("[ports]\nBasePort = 70000\n", "f.cfg"); }),
            "f.cfg:2: ports.BasePort: expected a whole number in 1..65535, got '70000'");
  EXPECT_EQ(error_of([] { parse_lsl_config("[ports]\nIPv6 = force\n", "f.cfg"); }),
            "f.cfg:2: ports.IPv6 = force: dnfkit speaks LSL over IPv4 only (allow or disable)");
  EXPECT_EQ(error_of([] { parse_lsl_config("# not a comment\n", "f.cfg"); }), "f.cfg:1: expected key = value");
  EXPECT_EQ(error_of([] { parse_lsl_config("[multicast]\nInterfaces = {10.0.0.300}\n", "f.cfg"); }),
            "f.cfg:2: multicast.Interfaces: '10.0.0.300' is not an IPv4 address");
  EXPECT_EQ(error_of([] { parse_lsl_config("[ports]\nAllowRandomPorts = maybe\n", "f.cfg"); }),
            "f.cfg:2: ports.AllowRandomPorts: expected true or false, got 'maybe'");
}

// Datagrams --------------------------------------------------------------------

TEST(LslDatagrams, ShortinfoQueryAndReply) {
  const auto d = shortinfo_query_datagram("session_id='default'", 16580, "12345678901234");
  EXPECT_EQ(d, "LSL:shortinfo\r\nsession_id='default'\r\n16580 12345678901234\r\n");
  EXPECT_EQ(datagram_kind(d), DatagramKind::shortinfo);
  const auto q = parse_shortinfo_query(d);
  EXPECT_EQ(q.query, "session_id='default'");
  EXPECT_EQ(q.return_port, 16580);
  EXPECT_EQ(q.query_id, "12345678901234");
  EXPECT_EQ(parse_shortinfo_query("LSL:shortinfo\n\n1 x").query, "");  // LF only, no final line end
  for (const char* bad : {"LSL:shortinfo\r\n", "LSL:shortinfo\r\nq\r\n", "LSL:shortinfo\r\nq\r\n0 id\r\n",
                          "LSL:shortinfo\r\nq\r\n65536 id\r\n", "LSL:shortinfo\r\nq\r\n80\r\n", "LSL:shortinfo\r\nq\r\nx id\r\n",
                          "LSL:timedata\r\nq\r\n80 id\r\n"}) {
    EXPECT_THROW(parse_shortinfo_query(bad), std::runtime_error) << bad;
  }
  EXPECT_THROW(parse_shortinfo_query("LSL:shortinfo\r\nq\r\n80 " + std::string(65, 'x') + "\r\n"), std::runtime_error);
  const auto reply = shortinfo_reply("42", "<info/>");
  EXPECT_EQ(shortinfo_reply_body(reply, "42"), std::optional<std::string_view>("<info/>"));
  EXPECT_EQ(shortinfo_reply_body("42  \r\n<info/>", "42"), std::optional<std::string_view>("<info/>"));
  EXPECT_FALSE(shortinfo_reply_body(reply, "43"));
  EXPECT_FALSE(shortinfo_reply_body("42", "42"));
}

TEST(LslDatagrams, TimeProbeAndReply) {
  const auto probe_text = time_probe_datagram(4711, 1234.567890123457);
  EXPECT_EQ(datagram_kind(probe_text), DatagramKind::timedata);
  const auto probe = parse_time_probe(probe_text);
  EXPECT_EQ(probe.wave_id, "4711");
  EXPECT_EQ(std::stod(probe.t0), 1234.567890123457);
  // liblsl's inlet writes t0 with 16 digits: echoed verbatim.
  const auto liblsl_probe = parse_time_probe("LSL:timedata\r\n4711 1234.567890123457\r\n");
  const auto reply = time_probe_reply(liblsl_probe, 2947.658831816, 2947.65888831);
  EXPECT_TRUE(reply.starts_with(" 4711 1234.567890123457 2947.65883181"));
  const auto parsed = parse_time_reply(reply);
  EXPECT_EQ(parsed.wave_id, 4711u);
  EXPECT_EQ(parsed.t0, 1234.567890123457);
  EXPECT_EQ(parsed.t1, 2947.658831816);  // 17 digits: exact
  EXPECT_EQ(parsed.t2, 2947.65888831);
  EXPECT_EQ(parse_time_reply(" 4711 1234.567890123457 2947.658831816 2947.65888831").t2, 2947.65888831);
  for (const char* bad : {"LSL:timedata\r\n", "LSL:timedata\r\nx 1\r\n", "LSL:timedata\r\n1 nan\r\n", "LSL:timedata\r\n1 inf\r\n",
                          "LSL:timedata\r\n1\r\n", "LSL:timedata\r\n-1 2\r\n"}) {
    EXPECT_THROW(parse_time_probe(bad), std::runtime_error) << bad;
  }
  for (const char* bad : {"", " 1 2 3", " 1 2 3 4 5", " 1 2 3 x", " -1 2 3 4", " 1 2 nan 4"}) {
    EXPECT_THROW(parse_time_reply(bad), std::runtime_error) << bad;
  }
}

// TCP requests -----------------------------------------------------------------

TEST(LslRequests, ScanFindsTheEndOfEachKind) {
  EXPECT_FALSE(scan_request("LSL:fullinfo").complete);
  auto s = scan_request("LSL:fullinfo\r\nmore");
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.kind, RequestKind::fullinfo);
  EXPECT_EQ(s.size, 14u);
  EXPECT_FALSE(scan_request("LSL:shortinfo\r\nname='x'").complete);
  EXPECT_EQ(scan_request("LSL:shortinfo\r\nname='x'\r\n").size, 25u);
  EXPECT_EQ(scan_request("LSL:streamfeed\r\n360 0\r\n").kind, RequestKind::streamfeed_100);
  EXPECT_FALSE(scan_request("LSL:streamfeed/110 u\r\nA: 1\r\n").complete);
  s = scan_request("LSL:streamfeed/110 u\r\nA: 1\r\n\r\nafter");
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.kind, RequestKind::streamfeed);
  EXPECT_EQ(s.size, 30u);
  EXPECT_TRUE(scan_request("LSL:streamfeed/110 u\n\n").complete);
  EXPECT_EQ(scan_request("GET / HTTP/1.1\r\n").kind, RequestKind::unknown);
  EXPECT_THROW(scan_request(std::string(kMaxRequestBytes + 1, 'x')), std::runtime_error);
  EXPECT_THROW(scan_request("LSL:streamfeed/110\r\n" + std::string(kMaxRequestBytes, 'x') + "\r\n"), std::runtime_error);
}

TEST(LslRequests, FeedRequestAsLiblslsInletSendsIt) {
  const auto info = example_info();
  const auto text = feed_request_text(info, 90000, 0);
  const auto scan = scan_request(text);
  ASSERT_TRUE(scan.complete);
  EXPECT_EQ(scan.size, text.size());
  const auto r = parse_feed_request(text);
  EXPECT_EQ(r.version, 110);
  EXPECT_EQ(r.uid, info.uid);
  EXPECT_EQ(r.max_buffer_length, 90000u);
  EXPECT_EQ(r.value_size, std::optional<std::uint64_t>(8));
  EXPECT_TRUE(r.has_ieee754_floats);
  // liblsl 1.16's own headers.
  const auto liblsl = parse_feed_request(
      "LSL:streamfeed/110 " + info.uid +
      "\r\nNative-Byte-Order: 1234\r\nEndian-Performance: 1.6e+09\r\nHas-IEEE754-Floats: 1\r\nSupports-Subnormals: 1\r\n"
      "Value-Size: 8\r\nData-Protocol-Version: 110\r\nMax-Buffer-Length: 90000\r\nMax-Chunk-Length: 0\r\nHostname: lab1\r\n"
      "Source-Id: x\r\nSession-Id: default\r\n\r\n");
  const auto answer = answer_feed_request(liblsl, info);
  ASSERT_TRUE(answer.accepted);
  EXPECT_EQ(answer.head, "LSL/110 200 OK\r\nUID: " + info.uid +
                             "\r\nByte-Order: 1234\r\nSuppress-Subnormals: 0\r\nData-Protocol-Version: 110\r\n\r\n");
  const auto response = parse_feed_response(answer.head);
  EXPECT_EQ(response.status, 200);
  EXPECT_EQ(response.uid, info.uid);
  EXPECT_EQ(response.byte_order, 1234);
  EXPECT_EQ(response.data_protocol_version, 110);
  // Keys are case-insensitive, ';' starts a comment, odd lines are ignored.
  const auto odd = parse_feed_request("LSL:streamfeed/110\r\nmax-BUFFER-length: 5 ; five\r\nno colon\r\nX-Unknown: y\r\n\r\n");
  EXPECT_EQ(odd.max_buffer_length, 5u);
  EXPECT_TRUE(odd.uid.empty());
  EXPECT_EQ(parse_feed_request("LSL:streamfeed/110\r\nProtocol-Version: 100\r\n\r\n").version, 100);
}

TEST(LslRequests, RefusalsAreLiblsls) {
  const auto info = example_info();
  const auto answer = [&](const std::string& request) { return answer_feed_request(parse_feed_request(request), info); };
  EXPECT_EQ(answer("LSL:streamfeed/200 " + info.uid + "\r\n\r\n").head, "LSL/110 505 Version not supported");
  EXPECT_EQ(answer("LSL:streamfeed/110 someone-else\r\n\r\n").head, "LSL/110 404 Not found");
  EXPECT_FALSE(answer("LSL:streamfeed/100\r\n\r\n").accepted);
  EXPECT_FALSE(answer("LSL:streamfeed/110\r\nValue-Size: 4\r\n\r\n").accepted);
  EXPECT_FALSE(answer("LSL:streamfeed/110\r\nHas-IEEE754-Floats: 0\r\n\r\n").accepted);
  EXPECT_FALSE(answer("LSL:streamfeed/110\r\nHas-IEEE754-Floats: true\r\n\r\n").accepted);  // liblsl reads true as 0
  EXPECT_TRUE(answer("LSL:streamfeed/110\r\n\r\n").accepted);
  EXPECT_NE(answer("LSL:streamfeed/110\r\nSupports-Subnormals: 0\r\n\r\n").head.find("Suppress-Subnormals: 1"), std::string::npos);
  EXPECT_EQ(error_of([] { parse_feed_request("LSL:streamfeed/110\r\nMax-Buffer-Length: lots\r\n\r\n"); }),
            "feed request: Max-Buffer-Length: 'lots' is not a non-negative integer");
  EXPECT_EQ(error_of([] { parse_feed_request("LSL:streamfeed/1x0\r\n\r\n"); }), "feed request: bad version '1x0'");
  EXPECT_THROW(parse_feed_request("LSL:fullinfo\r\n"), std::runtime_error);
  EXPECT_THROW(parse_feed_request("LSL:streamfeed/110\r\nValue-Size: -8\r\n\r\n"), std::runtime_error);
}

TEST(LslRequests, ResponsesAsAnInletChecksThem) {
  EXPECT_EQ(feed_response_end("LSL/110 200 OK\r\nUID: x\r\n\r\nDATA"), std::optional<std::size_t>(26));
  EXPECT_FALSE(feed_response_end("LSL/110 200 OK\r\nUID: x\r\n"));
  const auto refusal = parse_feed_response("LSL/110 404 Not found");
  EXPECT_EQ(refusal.status, 404);
  EXPECT_EQ(refusal.reason, "Not found");
  // Without Data-Protocol-Version liblsl's inlet assumes 1.00.
  EXPECT_EQ(parse_feed_response("LSL/110 200 OK\r\nUID: x\r\n\r\n").data_protocol_version, 100);
  for (const char* bad : {"", "LSL/110 200", "HTTP/1.1 200 OK", "LSL/x 200 OK", "LSL/110 2000 OK", "LSL/110 200 OK\r\nByte-Order: big\r\n\r\n"}) {
    EXPECT_THROW(parse_feed_response(bad), std::runtime_error) << bad;
  }
}

// Samples ----------------------------------------------------------------------

TEST(LslSamples, TestPatternsAreLiblsls) {
  const auto d = test_pattern_bytes(ChannelFormat::double64, 3);
  ASSERT_EQ(d.size(), 2 * (1 + 8 + 3 * 8u));
  const std::uint8_t timestamp[] = {0xc9, 0x76, 0xbe, 0x9f, 0x0c, 0x24, 0xfe, 0x40};
  EXPECT_EQ(d[0], 2);
  EXPECT_EQ(std::memcmp(d.data() + 1, timestamp, 8), 0);
  EXPECT_EQ(test_pattern_values(ChannelFormat::double64, 3, 4), (std::vector<double>{16777221, -16777222, 16777223}));
  EXPECT_EQ(test_pattern_values(ChannelFormat::double64, 2, 2), (std::vector<double>{16777219, -16777220}));
  EXPECT_EQ(test_pattern_values(ChannelFormat::float32, 4, 4), (std::vector<double>{4, -5, 6, -7}));
  EXPECT_EQ(test_pattern_values(ChannelFormat::float32, 2, 2), (std::vector<double>{2, -3}));
  EXPECT_EQ(test_pattern_values(ChannelFormat::int8, 2, 4), (std::vector<double>{5, -6}));
  EXPECT_EQ(test_pattern_values(ChannelFormat::int16, 1, 4), (std::vector<double>{261}));
  EXPECT_EQ(test_pattern_values(ChannelFormat::int64, 1, 2), (std::vector<double>{2147483651.0}));
  EXPECT_EQ(test_pattern_strings(3, 4), (std::vector<std::string>{"10", "-11", "12"}));
  // float32 pattern 4, channel 0 = 4.0f: 00 00 80 40.
  const auto f = test_pattern_bytes(ChannelFormat::float32, 1);
  EXPECT_EQ(std::vector<std::uint8_t>(f.begin() + 9, f.begin() + 13), (std::vector<std::uint8_t>{0x00, 0x00, 0x80, 0x40}));
}

TEST(LslSamples, DecoderReadsAnyChunkingAndDeducesTimestamps) {
  std::vector<std::uint8_t> bytes = test_pattern_bytes(ChannelFormat::double64, 2);
  const std::vector<double> values{-0.0, std::numeric_limits<double>::denorm_min()};
  std::vector<std::uint8_t> sample(numeric_sample_bytes(ChannelFormat::double64, 2));
  encode_numeric_sample(ChannelFormat::double64, 1000.25, values, sample.data());
  bytes.insert(bytes.end(), sample.begin(), sample.end());
  // A deduced sample: tag 1 and the values.
  bytes.push_back(kTagDeduced);
  bytes.insert(bytes.end(), sample.begin() + 9, sample.end());
  for (std::size_t piece : {std::size_t{1}, std::size_t{3}, std::size_t{7}, bytes.size()}) {
    SampleDecoder decoder(ChannelFormat::double64, 2, 250, false);
    std::vector<double> stamps, got;
    for (std::size_t at = 0; at < bytes.size(); at += piece) {
      std::span<const std::uint8_t> input(bytes.data() + at, std::min(piece, bytes.size() - at));
      while (decoder.next(input)) {
        stamps.push_back(decoder.timestamp());
        got.insert(got.end(), decoder.values().begin(), decoder.values().end());
      }
      EXPECT_TRUE(input.empty());
    }
    ASSERT_EQ(stamps.size(), 4u) << piece;
    EXPECT_EQ(stamps[0], kTestPatternTimestamp);
    EXPECT_EQ(stamps[2], 1000.25);
    EXPECT_EQ(stamps[3], 1000.25 + 1.0 / 250);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(got[4]), std::bit_cast<std::uint64_t>(-0.0));  // bit for bit
    EXPECT_EQ(got[5], std::numeric_limits<double>::denorm_min());
    EXPECT_EQ(got[7], got[5]);
  }
}

TEST(LslSamples, EveryFormatRoundTripsAndBigEndianIsRead) {
  for (const auto format : {ChannelFormat::float32, ChannelFormat::double64, ChannelFormat::int8, ChannelFormat::int16,
                            ChannelFormat::int32, ChannelFormat::int64}) {
    const auto bytes = test_pattern_bytes(format, 5);
    SampleDecoder decoder(format, 5, 0, false);
    std::span<const std::uint8_t> input(bytes);
    ASSERT_TRUE(decoder.next(input));
    EXPECT_EQ(std::vector<double>(decoder.values().begin(), decoder.values().end()), test_pattern_values(format, 5, 4))
        << to_string(format);
    ASSERT_TRUE(decoder.next(input));
    EXPECT_EQ(std::vector<double>(decoder.values().begin(), decoder.values().end()), test_pattern_values(format, 5, 2));
    EXPECT_TRUE(input.empty());
  }
  // The same double sample in big-endian order.
  std::vector<std::uint8_t> sample(numeric_sample_bytes(ChannelFormat::double64, 1));
  const double v[] = {1.5};
  encode_numeric_sample(ChannelFormat::double64, 2.0, v, sample.data());
  std::reverse(sample.begin() + 1, sample.begin() + 9);
  std::reverse(sample.begin() + 9, sample.end());
  SampleDecoder big(ChannelFormat::double64, 1, 0, true);
  std::span<const std::uint8_t> input(sample);
  ASSERT_TRUE(big.next(input));
  EXPECT_EQ(big.timestamp(), 2.0);
  EXPECT_EQ(big.values()[0], 1.5);
  // Integers are rounded and clamped on the way out; NaN is 0.
  std::vector<std::uint8_t> ints(numeric_sample_bytes(ChannelFormat::int8, 3));
  const double iv[] = {2.6, 1000, std::nan("")};
  encode_numeric_sample(ChannelFormat::int8, 0, iv, ints.data());
  EXPECT_EQ(ints[9], 3);
  EXPECT_EQ(ints[10], 127);
  EXPECT_EQ(ints[11], 0);
}

TEST(LslSamples, StringsWithEveryLengthWidth) {
  std::vector<std::uint8_t> bytes = test_pattern_bytes(ChannelFormat::string, 2);
  const std::string long_one(300, 'x');
  const std::vector<std::string_view> values{"gap 12 samples (EOF), bridged", long_one};
  append_string_sample(bytes, 5.5, values);
  EXPECT_EQ(bytes.size(), test_pattern_bytes(ChannelFormat::string, 2).size() + string_sample_bytes(values));
  // A two-byte length width (liblsl never writes it, but reads it).
  bytes.insert(bytes.end(), {kTagDeduced, 2, 3, 0, 'a', 'b', 'c', 1, 0});
  SampleDecoder decoder(ChannelFormat::string, 2, 0, false);
  std::span<const std::uint8_t> input(bytes);
  ASSERT_TRUE(decoder.next(input));
  EXPECT_EQ(std::vector<std::string>(decoder.strings().begin(), decoder.strings().end()), test_pattern_strings(2, 4));
  ASSERT_TRUE(decoder.next(input));
  ASSERT_TRUE(decoder.next(input));
  EXPECT_EQ(decoder.strings()[0], values[0]);
  EXPECT_EQ(decoder.strings()[1], long_one);
  EXPECT_EQ(decoder.timestamp(), 5.5);
  ASSERT_TRUE(decoder.next(input));
  EXPECT_EQ(decoder.strings()[0], "abc");
  EXPECT_EQ(decoder.strings()[1], "");
  EXPECT_EQ(decoder.timestamp(), 5.5);  // irregular: the previous one
}

TEST(LslSamples, MalformedSamplesAreErrors) {
  const auto fails = [](ChannelFormat format, std::vector<std::uint8_t> bytes, std::size_t limit = 1 << 20) {
    SampleDecoder decoder(format, 1, 0, false, limit);
    std::span<const std::uint8_t> input(bytes);
    return error_of([&] {
      while (decoder.next(input)) {
      }
    });
  };
  EXPECT_EQ(fails(ChannelFormat::double64, {3}), "sample 0: tag 3 is neither 1 nor 2");
  EXPECT_EQ(fails(ChannelFormat::string, {1, 3, 0, 0, 0}), "sample 0: string length width 3 is not 1, 2, 4 or 8");
  EXPECT_EQ(fails(ChannelFormat::string, {1, 8, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff}),
            "sample 0: strings longer than 1048576 bytes");
  EXPECT_EQ(fails(ChannelFormat::string, {1, 1, 5, 'a', 'b', 'c', 'd', 'e', 1, 1, 11}, 10), "sample 1: strings longer than 10 bytes");
  EXPECT_THROW(SampleDecoder(ChannelFormat::float32, kMaxChannels + 1, 0, false), std::invalid_argument);
}
