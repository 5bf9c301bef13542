// Numbers and CSV lines of the analysis' files (cell_text.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cell_text.hpp"

namespace rheo::analysis_detail {
namespace {

TEST(CellText, FormatGIsPrintfsG) {
  EXPECT_EQ(format_g(0.1, 12), "0.1");
  EXPECT_EQ(format_g(1.0 / 3.0, 6), "0.333333");
  EXPECT_EQ(format_g(1e-5, 6), "1e-05");
  EXPECT_EQ(format_g(0.1, 17), "0.10000000000000001");
  EXPECT_EQ(format_g(std::numeric_limits<double>::quiet_NaN(), 12), "nan");
  EXPECT_EQ(format_g(-std::numeric_limits<double>::infinity(), 12), "-inf");
}

TEST(CellText, FiniteGLeavesANumberThatIsNoneBlank) {
  EXPECT_EQ(finite_g(12345.678), "12345.678");
  EXPECT_EQ(finite_g(12345.678, 3), "1.23e+04");
  EXPECT_EQ(finite_g(std::numeric_limits<double>::quiet_NaN()), "");
  EXPECT_EQ(finite_g(std::numeric_limits<double>::infinity(), 3), "");
}

TEST(CellText, CsvLineQuotesOnlyTheCellsThatNeedIt) {
  EXPECT_EQ(csv_line({}), "\n");
  EXPECT_EQ(csv_line({"a", "", " b "}), "a,, b \n");
  EXPECT_EQ(csv_line({"x,y", "say \"hi\"", "two\nlines", "cr\r"}),
            "\"x,y\",\"say \"\"hi\"\"\",\"two\nlines\",\"cr\r\"\n");
}

}  // namespace
}  // namespace rheo::analysis_detail
