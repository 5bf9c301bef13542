#pragma once
// The stored form of a time series (docs/database.md, "Time series"): blocks of up to
// kMaxBlockSamples samples of the stored columns (kStoredSeriesColumns), column by column, each
// column transformed so that what repeats becomes zero bytes (step: differences; measured
// values: XOR with the previous sample or with a prediction from other columns), its bytes
// shuffled (byte k of every value together) and compressed with zstd. Lossless: decoding gives
// every value back bit for bit, NaN payloads and signed zeros included.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "rheo/series_derive.hpp"

namespace rheo {

/// Samples per block the Store writes; decoding accepts up to kMaxBlockSamples.
inline constexpr std::size_t kSeriesBlockSamples = 4096;
inline constexpr std::size_t kMaxBlockSamples = std::size_t{1} << 16;

/// The stored columns of consecutive samples, columnar. columns[c] is kStoredSeriesColumns[c+1].
struct SeriesBlock {
  static constexpr std::size_t kValueColumns = kStoredSeriesColumns.size() - 1;
  std::vector<std::int64_t> steps;
  std::array<std::vector<double>, kValueColumns> columns;

  std::size_t size() const { return steps.size(); }
  void clear();
  /// Appends the stored columns of ROW (a full series row; its derived columns are ignored).
  void push_back(std::int64_t step, const SeriesValues& row);
  /// Writes sample I's stored columns into OUT (its derived columns are left as they are; a
  /// column the decoding left out is NaN).
  void fill_row(std::size_t i, SeriesValues& out) const;
};

/// A stored block that is not one (bad magic, truncated, a size that disagrees, a zstd error);
/// what() names the column and the fault.
class SeriesCodecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct EncodedSeriesBlock {
  std::string bytes;
  /// Bytes of each stored column (kStoredSeriesColumns order), payload and its header.
  std::array<std::size_t, kStoredSeriesColumns.size()> column_bytes{};
};

/// Encodes BLOCK (1 to kMaxBlockSamples samples). ATOMS (> 0 when known) lets Z be kept as
/// contact counts. LEVEL is zstd's. Throws std::invalid_argument for an empty or oversized block.
EncodedSeriesBlock encode_series_block(const SeriesBlock& block, std::int64_t atoms, int level = 3);

/// A set of stored columns: bit c is kStoredSeriesColumns[c].
using StoredColumnMask = std::uint32_t;
inline constexpr StoredColumnMask kAllStoredColumns = (StoredColumnMask{1} << 23) - 1;

/// Decodes BYTES into OUT (replacing its content): the columns of COLUMNS and those they are
/// predicted from (step always; phi needs the box lengths, fabric_zz fabric_xx and fabric_yy);
/// the others are left empty. Throws SeriesCodecError.
void decode_series_block(std::string_view bytes, SeriesBlock& out,
                         StoredColumnMask columns = kAllStoredColumns);

/// The number of samples BYTES holds (from its header). Throws SeriesCodecError.
std::size_t series_block_samples(std::string_view bytes);

}  // namespace rheo
