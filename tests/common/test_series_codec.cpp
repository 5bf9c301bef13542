#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <random>

#include "rheo/series_codec.hpp"

namespace rheo {
namespace {

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

SeriesBlock random_block(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise;
  SeriesBlock b;
  SeriesValues row{};
  for (std::size_t i = 0; i < n; ++i) {
    for (double& v : row) v = noise(rng);
    row[series_index("Z")] = static_cast<double>(5000 + rng() % 900) / 1000.0;
    row[series_index("lx")] = 10 + 1e-3 * noise(rng);
    b.push_back(static_cast<std::int64_t>(100 * (i + 1)), row);
  }
  return b;
}

void expect_same(const SeriesBlock& a, const SeriesBlock& b) {
  ASSERT_EQ(a.steps, b.steps);
  for (std::size_t c = 0; c < a.columns.size(); ++c) {
    ASSERT_EQ(a.columns[c].size(), b.columns[c].size());
    for (std::size_t i = 0; i < a.columns[c].size(); ++i) {
      ASSERT_EQ(bits(a.columns[c][i]), bits(b.columns[c][i]))
          << kStoredSeriesColumns[c + 1] << " of sample " << i;
    }
  }
}

TEST(SeriesCodec, RoundTripsEveryBitIncludingNaNsInfinitiesAndSignedZeros) {
  SeriesBlock block = random_block(5000, 1);
  const double specials[] = {std::numeric_limits<double>::quiet_NaN(),
                             -std::numeric_limits<double>::quiet_NaN(),
                             std::bit_cast<double>(std::uint64_t{0x7ff0000000000123}),
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(),
                             -0.0,
                             0.0,
                             std::numeric_limits<double>::denorm_min(),
                             std::numeric_limits<double>::max()};
  for (auto& column : block.columns) {
    for (std::size_t k = 0; k < std::size(specials); ++k) column[10 * k + 3] = specials[k];
  }
  block.steps[7] = std::numeric_limits<std::int64_t>::max();
  block.steps[8] = std::numeric_limits<std::int64_t>::min();
  SeriesBlock decoded;
  decode_series_block(encode_series_block(block, 1000).bytes, decoded);
  expect_same(block, decoded);
  // Without the atom count (or with a wrong one) Z is kept as plain values, as exactly.
  decode_series_block(encode_series_block(block, 0).bytes, decoded);
  expect_same(block, decoded);
  decode_series_block(encode_series_block(block, 7).bytes, decoded);
  expect_same(block, decoded);
}

TEST(SeriesCodec, SmoothAndCountedColumnsCostAlmostNothing) {
  SeriesBlock block = random_block(4096, 2);
  // time = 0.5 (i + 1)
  for (std::size_t i = 0; i < block.size(); ++i)
    block.columns[0][i] = 0.5 * static_cast<double>(i + 1);
  const EncodedSeriesBlock e = encode_series_block(block, 1000);
  EXPECT_LT(e.column_bytes[0], 200u);       // steps 100 apart
  EXPECT_LT(e.column_bytes[1], 4096u);      // time
  EXPECT_LT(e.column_bytes[3], 2u * 4096);  // Z as contact counts
}

TEST(SeriesCodec, ABlockThatIsNotOneIsAnErrorNamingWhatIsWrong) {
  const std::string good = encode_series_block(random_block(100, 3), 1000).bytes;
  SeriesBlock out;
  auto message = [&](const std::string& bytes) {
    try {
      decode_series_block(bytes, out);
    } catch (const SeriesCodecError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("").find("not a block"), std::string::npos);
  EXPECT_NE(message("XXXX" + good.substr(4)).find("not a block"), std::string::npos);
  for (std::size_t cut : {good.size() - 1, good.size() / 2, std::size_t{12}, std::size_t{40}}) {
    EXPECT_NE(message(good.substr(0, cut)), "no error") << cut;
  }
  EXPECT_NE(message(good + "x").find("after the last column"), std::string::npos);
  std::string huge = good;
  huge[4] = '\xff';
  huge[5] = '\xff';
  huge[6] = '\xff';
  EXPECT_NE(message(huge).find("samples, expected 1 to"), std::string::npos) << message(huge);
  std::string flipped = good;
  flipped[flipped.size() - 3] = static_cast<char>(flipped[flipped.size() - 3] ^ 0x55);
  EXPECT_NE(message(flipped), "no error");
  std::string transform = good;
  transform[4 + 4 + 1] = 9;  // the step column's transform
  EXPECT_NE(message(transform).find("unknown transform"), std::string::npos) << message(transform);
  EXPECT_THROW(encode_series_block(SeriesBlock{}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace rheo
