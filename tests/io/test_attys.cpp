#include <gtest/gtest.h>

#include <cmath>

#include "dnfkit/io/attys_protocol.hpp"

using namespace dnfkit::io::attys;

// The three worked frames of the protocol notes. Tolerances: the notes
// print 5 significant digits.
TEST(AttysProtocol, WorkedFrameStandard250Hz) {
  const Settings s{.rate = Rate::hz250, .gain1 = 1, .gain2 = 1, .accel_range = 3};
  const auto d = decode_base64("ig2AO/l/oCoAgACAAIiJgACA734=", s, false);
  ASSERT_TRUE(d);
  ASSERT_EQ(d->count, 1u);
  const auto& x = d->samples[0];
  EXPECT_EQ(x.ch1_code, 0x800D8Au);
  EXPECT_EQ(x.ch2_code, 0x7FF93Bu);
  EXPECT_NEAR(x.ch1, 0.99989e-3, 0.00001e-3);
  EXPECT_NEAR(x.ch2, -0.49995e-3, 0.00001e-3);
  EXPECT_TRUE(x.din0);
  EXPECT_FALSE(x.din1);
  EXPECT_TRUE(x.charging);
  EXPECT_EQ(x.timestamp, 42);
  EXPECT_NEAR(x.accel[0], 0.0, 1e-12);
  EXPECT_NEAR(x.accel[1], 0.0, 1e-12);
  EXPECT_NEAR(x.accel[2], 9.80665, 1e-5);
  EXPECT_NEAR(x.mag[0], 20.07e-6, 0.01e-6);
  EXPECT_NEAR(x.mag[1], 0.0, 1e-12);
  EXPECT_NEAR(x.mag[2], -39.99e-6, 0.01e-6);
  // And back: the same fields give the same line.
  FrameFields f{.ch1a = x.ch1_code, .ch2a = x.ch2_code, .gpio = x.gpio, .timestamp = 42,
                .accel = {0x8000, 0x8000, 0x8800}, .mag = {0x8089, 0x8000, 0x7eef}};
  EXPECT_EQ(base64_line(pack_frame(f, false)), "ig2AO/l/oCoAgACAAIiJgACA734=\r\n");
}

TEST(AttysProtocol, WorkedFrameGain6And2g) {
  const Settings s{.gain1 = 0, .gain2 = 0, .accel_range = 0};
  const auto d = decode_base64("S2SAAACAAP8AYACAAMAAgACAAIA=", s, false);
  ASSERT_TRUE(d);
  const auto& x = d->samples[0];
  EXPECT_NEAR(x.ch1, 1.23448e-3, 0.00001e-3);
  EXPECT_EQ(x.ch2, 0.0);
  EXPECT_EQ(x.gpio, 0);
  EXPECT_EQ(x.timestamp, 255);
  EXPECT_NEAR(x.accel[0], -4.9033, 1e-4);
  EXPECT_NEAR(x.accel[1], 0.0, 1e-12);
  EXPECT_NEAR(x.accel[2], 9.8067, 1e-4);
  for (const double m : x.mag) EXPECT_EQ(m, 0.0);
}

TEST(AttysProtocol, WorkedFrameHighSpeed500Hz) {
  const Settings s{.rate = Rate::hz500, .gain1 = 6, .gain2 = 6, .accel_range = 3};
  const auto d = decode_base64("IAiA4Pd/wAmAgPl/QIgAgACIAIA=", s, true);
  ASSERT_TRUE(d);
  ASSERT_EQ(d->count, 2u);
  EXPECT_NEAR(d->samples[0].ch1, 50.004e-6, 0.001e-6);
  EXPECT_NEAR(d->samples[0].ch2, -50.004e-6, 0.001e-6);
  EXPECT_NEAR(d->samples[1].ch1, 60.005e-6, 0.001e-6);
  EXPECT_NEAR(d->samples[1].ch2, -40.003e-6, 0.001e-6);
  EXPECT_EQ(d->samples[0].gpio, 0x40);
  EXPECT_TRUE(d->samples[1].din1);
  EXPECT_EQ(d->samples[0].timestamp, 0x88);
  EXPECT_NEAR(d->samples[1].accel[1], 9.80665, 1e-5);
}

TEST(AttysProtocol, RejectsMalformedLines) {
  const Settings s;
  EXPECT_FALSE(decode_base64("ig2AO/l/oCoAgACAAIiJgACA734", s, false));     // 27 characters
  EXPECT_FALSE(decode_base64("ig2AO/l/oCoAgACAAIiJgACA73!=", s, false));    // not base64
  EXPECT_FALSE(decode_base64("ig2AO/l/oCoAgACAAIiJgACA734=x", s, false));   // too long
  EXPECT_FALSE(decode_base64("", s, false));
  EXPECT_FALSE(decode_text("01,2a,8000", s));
  EXPECT_FALSE(base64_decode("ab=c"));
}

TEST(AttysProtocol, TextModeRoundTrip) {
  const Settings s;
  const FrameFields f{.ch1a = 0x812345, .ch2a = 0x7abcde, .gpio = 0x20, .timestamp = 7, .accel = {1, 2, 3}, .mag = {4, 5, 6}};
  const auto line = text_line(f);
  EXPECT_EQ(line, "01,07,0001,0002,0003,0004,0005,0006,812345,7abcde,20\r\n");
  const auto d = decode_text(line.substr(0, line.size() - 2), s);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->samples[0].ch1_code, 0x812345u);
  EXPECT_EQ(d->samples[0].timestamp, 7);
  EXPECT_TRUE(d->samples[0].din0);
}

TEST(AttysProtocol, ConversionsAndCommands) {
  for (int g = 0; g <= 6; ++g) {
    for (const std::uint32_t code : {0u, 1u, 0x7fffffu, 0x800000u, 0x800001u, 0xffffffu}) {
      EXPECT_EQ(volts_to_code(code_to_volts(code, g), g), code);
    }
  }
  EXPECT_NEAR(code_to_volts(0x800001, 1), 288.5e-9, 0.1e-9);  // one LSB at gain x1
  EXPECT_EQ(gain_index(12), 6);
  EXPECT_THROW(gain_index(5), std::invalid_argument);
  const auto cmds = startup_commands({.rate = Rate::hz500, .gain1 = 1, .gain2 = 6, .accel_range = 3});
  EXPECT_EQ(cmds[0], "x=0");
  EXPECT_EQ(cmds[2], "r=2");
  EXPECT_EQ(cmds[4], "a=16");
  EXPECT_EQ(cmds[5], "b=96");
  for (const auto& c : cmds) EXPECT_LE(c.size(), 7u);
}

TEST(AttysProtocol, TimestampDropsAcrossTheWrap) {
  TimestampTracker t;
  EXPECT_EQ(t.update(250), 0u);  // synchronises
  EXPECT_EQ(t.update(251), 0u);
  EXPECT_EQ(t.update(255), 3u);  // 252, 253, 254 lost
  EXPECT_EQ(t.update(0), 0u);    // the wrap is an ordinary step
  EXPECT_EQ(t.update(5), 4u);    // 1..4 lost across nothing special
  EXPECT_EQ(t.update(254), 0u);  // a jump of 248: cannot tell, resync
  EXPECT_TRUE(t.resynced());
  EXPECT_EQ(t.update(3), 4u);    // 255, 0, 1, 2 lost across the wrap
}

TEST(AttysProtocol, ArrivalTimingFindsLostLinesAt500Hz) {
  ArrivalTracker a(1.0 / 250);
  double t = 0;
  for (int i = 0; i < 100; ++i, t += 0.004) EXPECT_EQ(a.update(t), 0u);
  // Jitter and a burst: no drops.
  EXPECT_EQ(a.update(t + 0.03), 0u);
  t += 0.004;
  for (int i = 0; i < 8; ++i, t += 0.004) EXPECT_EQ(a.update(t + 0.03 - 0.004 * i), 0u);
  // A silence of 200 lines (0.8 s): about 200 lost.
  t += 200 * 0.004;
  const auto lost = a.update(t);
  EXPECT_GE(lost, 175u);
  EXPECT_LE(lost, 200u);
}
