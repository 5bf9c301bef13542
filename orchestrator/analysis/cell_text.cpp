// format_g, finite_g, csv_line: numbers and CSV lines for the analysis' files.
#include "cell_text.hpp"

#include <cmath>
#include <cstdio>

#include "rheo/util/encode.hpp"

namespace rheo::analysis_detail {

std::string format_g(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string finite_g(double v, int digits) {
  return std::isfinite(v) ? format_g(v, digits) : std::string();
}

std::string csv_line(const std::vector<std::string>& cells) {
  std::string out;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    if (k) out += ',';
    util::append_csv_field(out, cells[k]);
  }
  out += '\n';
  return out;
}

}  // namespace rheo::analysis_detail
