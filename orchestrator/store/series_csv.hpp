#pragma once
// Reader of a worker's series.csv (format: common/include/rheo/series_format.hpp), private to
// the Store. Malformed content throws SeriesFormatError "FILE:LINE: what"; a file that cannot
// be opened, StoreError.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string_view>
#include <vector>

namespace rheo::series {

/// Reads FILE. The header must name distinct columns of kSeriesColumns (any order; `step`
/// required; missing columns are allowed and stay NULL). Then ON_HEADER(columns) is called
/// with, for each field of a line, its index in kSeriesColumns; then ON_ROW(step, values) for
/// each sample, values[i] being field i (NaN for "nan"). Rules checked: every line has as many
/// fields as the header, every field is a number, `step` is an integer and strictly increases.
/// Returns the number of samples. With DERIVED_IN_FIRST_ROW_ONLY the derived columns
/// (series_derive.hpp) of every row after the first are checked to be numbers but not
/// converted: their values are NaN (the Store recomputes them; conversion is most of the cost).
std::int64_t read(const std::filesystem::path& file,
                  const std::function<void(const std::vector<std::size_t>&)>& on_header,
                  const std::function<void(std::int64_t, const std::vector<double>&)>& on_row,
                  bool derived_in_first_row_only = false);

/// Whether TEXT is a number as the reader accepts one (what std::from_chars reads in full, after
/// an optional '+'), without converting it. Out-of-range exponents are accepted.
bool is_number_text(std::string_view text);

}  // namespace rheo::series
