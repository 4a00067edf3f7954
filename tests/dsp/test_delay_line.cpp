#include <gtest/gtest.h>

#include "dnfkit/dsp/delay_line.hpp"

using dnfkit::dsp::DelayLine;

TEST(DelayLine, IndexZeroIsNewest) {
  DelayLine<double> d(4);
  for (int v = 1; v <= 10; ++v) {
    d.push(v);
    for (std::size_t k = 0; k < 4; ++k) {
      const double expected = v - static_cast<int>(k) > 0 ? v - static_cast<double>(k) : 0.0;
      ASSERT_EQ(d[k], expected) << "after pushing " << v << ", k " << k;
      ASSERT_EQ(d.newest_first()[k], expected);
    }
  }
}

TEST(DelayLine, SpanStaysContiguousAcrossManyWraps) {
  DelayLine<int> d(7);
  for (int v = 0; v < 1000; ++v) {
    d.push(v);
    const auto w = d.newest_first();
    ASSERT_EQ(w.size(), 7u);
    if (v >= 6) {
      for (std::size_t k = 0; k < 7; ++k) ASSERT_EQ(w[k], v - static_cast<int>(k));
    }
  }
}

TEST(DelayLine, LengthOneHoldsTheLastSample) {
  DelayLine<double> d(1);
  d.push(3.0);
  d.push(4.0);
  EXPECT_EQ(d[0], 4.0);
}

TEST(DelayLine, ResetZeroesAndAtChecksBounds) {
  DelayLine<double> d(3);
  d.push(1.0);
  d.push(2.0);
  d.reset();
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(d.at(k), 0.0);
  EXPECT_THROW((void)d.at(3), std::out_of_range);
  EXPECT_THROW(DelayLine<double>(0), std::invalid_argument);
}
