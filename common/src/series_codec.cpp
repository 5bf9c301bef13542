#include "rheo/series_codec.hpp"

#include <zstd.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

namespace rheo {
namespace {

// Block layout (all integers little-endian):
//   "RSB1", u32 samples, u8 columns (= kStoredSeriesColumns.size()),
//   per column: u8 transform, i64 parameter, u32 payload bytes,
//   the payloads in column order (each one zstd frame of samples x 8 bytes).
constexpr std::string_view kMagic = "RSB1";
constexpr std::size_t kColumnHeader = 1 + 8 + 4;

enum class Transform : std::uint8_t {
  step_delta = 1,        ///< int64: differences to the previous value, zigzag
  xor_previous = 2,      ///< double: bits XOR the previous sample's bits
  xor_phi_volume = 3,    ///< phi: bits XOR phi_{i-1} V_{i-1} / V_i (V = lx ly lz)
  xor_trace_free = 4,    ///< fabric_zz: bits XOR -(fabric_xx + fabric_yy)
  count_over_atoms = 5,  ///< Z = k / parameter with integral k: k as step_delta
};

constexpr std::size_t kValues = SeriesBlock::kValueColumns;

constexpr std::size_t value_index(std::string_view name) {
  for (std::size_t c = 1; c < kStoredSeriesColumns.size(); ++c) {
    if (kStoredSeriesColumns[c] == name) return c - 1;
  }
  return kValues;
}
constexpr std::size_t kPhi = value_index("phi"), kZ = value_index("Z"),
                      kFabricXx = value_index("fabric_xx"), kFabricYy = value_index("fabric_yy"),
                      kFabricZz = value_index("fabric_zz"), kLx = value_index("lx"),
                      kLy = value_index("ly"), kLz = value_index("lz");

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}
double from_bits(std::uint64_t b) {
  return std::bit_cast<double>(b);
}
std::uint64_t zigzag(std::int64_t v) {
  return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}
std::int64_t unzigzag(std::uint64_t v) {
  return static_cast<std::int64_t>(v >> 1) ^ -static_cast<std::int64_t>(v & 1);
}

double phi_prediction(const SeriesBlock& b, std::size_t i) {
  const auto& lx = b.columns[kLx];
  const auto& ly = b.columns[kLy];
  const auto& lz = b.columns[kLz];
  const double before = lx[i - 1] * ly[i - 1] * lz[i - 1];
  const double now = lx[i] * ly[i] * lz[i];
  return b.columns[kPhi][i - 1] * (before / now);
}

double trace_free_prediction(const SeriesBlock& b, std::size_t i) {
  return -(b.columns[kFabricXx][i] + b.columns[kFabricYy][i]);
}

/// Words to bytes, byte k of every word together.
void shuffle(const std::vector<std::uint64_t>& words, std::string& out) {
  const std::size_t n = words.size();
  out.resize(n * 8);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t w = words[i];
    for (std::size_t k = 0; k < 8; ++k) out[k * n + i] = static_cast<char>((w >> (8 * k)) & 0xff);
  }
}

void unshuffle(const std::string& bytes, std::vector<std::uint64_t>& words) {
  const std::size_t n = bytes.size() / 8;
  words.assign(n, 0);
  for (std::size_t k = 0; k < 8; ++k) {
    const auto* plane = reinterpret_cast<const unsigned char*>(bytes.data() + k * n);
    for (std::size_t i = 0; i < n; ++i) words[i] |= static_cast<std::uint64_t>(plane[i]) << (8 * k);
  }
}

struct CompressContext {
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ZSTD_DCtx* dctx = ZSTD_createDCtx();
  CompressContext() = default;
  CompressContext(const CompressContext&) = delete;
  CompressContext& operator=(const CompressContext&) = delete;
  ~CompressContext() {
    ZSTD_freeCCtx(cctx);
    ZSTD_freeDCtx(dctx);
  }
};

CompressContext& context() {
  thread_local CompressContext c;
  return c;
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) out += static_cast<char>((v >> (8 * k)) & 0xff);
}
void put_i64(std::string& out, std::int64_t v) {
  const auto u = static_cast<std::uint64_t>(v);
  for (int k = 0; k < 8; ++k) out += static_cast<char>((u >> (8 * k)) & 0xff);
}
std::uint64_t get_le(std::string_view bytes, std::size_t at, int width) {
  std::uint64_t v = 0;
  for (int k = 0; k < width; ++k) {
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[at + k])) << (8 * k);
  }
  return v;
}

std::string column_name(std::size_t stored) {
  return "series block, column " + std::string(kStoredSeriesColumns[stored]);
}

/// The words a column is stored as, and its transform and parameter.
struct ColumnWords {
  Transform transform = Transform::xor_previous;
  std::int64_t parameter = 0;
  std::vector<std::uint64_t> words;
};

ColumnWords delta_words(const std::vector<std::int64_t>& values, Transform transform,
                        std::int64_t parameter) {
  ColumnWords out{transform, parameter, {}};
  out.words.resize(values.size());
  std::int64_t previous = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    // Wrapping difference: exact for any int64 pair.
    out.words[i] = zigzag(static_cast<std::int64_t>(static_cast<std::uint64_t>(values[i]) -
                                                    static_cast<std::uint64_t>(previous)));
    previous = values[i];
  }
  return out;
}

ColumnWords value_words(const SeriesBlock& block, std::size_t c, std::int64_t atoms) {
  const std::vector<double>& v = block.columns[c];
  const std::size_t n = v.size();
  if (c == kZ && atoms > 0 && atoms < (std::int64_t{1} << 40)) {
    std::vector<std::int64_t> counts(n);
    const auto a = static_cast<double>(atoms);
    bool exact = true;
    for (std::size_t i = 0; i < n && exact; ++i) {
      const double k = std::nearbyint(v[i] * a);
      exact = std::isfinite(k) && std::fabs(k) < 9.0e15 && bits(k / a) == bits(v[i]);
      if (exact) counts[i] = static_cast<std::int64_t>(k);
    }
    if (exact) return delta_words(counts, Transform::count_over_atoms, atoms);
  }
  ColumnWords out;
  out.words.resize(n);
  if (c == kPhi) out.transform = Transform::xor_phi_volume;
  if (c == kFabricZz) out.transform = Transform::xor_trace_free;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t reference = 0;
    if (out.transform == Transform::xor_trace_free) {
      reference = bits(trace_free_prediction(block, i));
    } else if (i > 0) {
      reference =
          bits(out.transform == Transform::xor_phi_volume ? phi_prediction(block, i) : v[i - 1]);
    }
    out.words[i] = bits(v[i]) ^ reference;
  }
  return out;
}

}  // namespace

void SeriesBlock::clear() {
  steps.clear();
  for (auto& c : columns) c.clear();
}

/// Index in kSeriesColumns of each stored column.
constexpr auto kStoredIndex = [] {
  std::array<std::size_t, kStoredSeriesColumns.size()> index{};
  for (std::size_t c = 0; c < kStoredSeriesColumns.size(); ++c) {
    index[c] = series_index(kStoredSeriesColumns[c]);
  }
  return index;
}();

void SeriesBlock::push_back(std::int64_t step, const SeriesValues& row) {
  steps.push_back(step);
  for (std::size_t c = 0; c < kValueColumns; ++c) columns[c].push_back(row[kStoredIndex[c + 1]]);
}

void SeriesBlock::fill_row(std::size_t i, SeriesValues& out) const {
  const auto& kIndex = kStoredIndex;
  out[kIndex[0]] = static_cast<double>(steps[i]);
  for (std::size_t c = 0; c < kValueColumns; ++c) {
    out[kIndex[c + 1]] =
        columns[c].empty() ? std::numeric_limits<double>::quiet_NaN() : columns[c][i];
  }
}

EncodedSeriesBlock encode_series_block(const SeriesBlock& block, std::int64_t atoms, int level) {
  const std::size_t n = block.size();
  if (n == 0 || n > kMaxBlockSamples) {
    throw std::invalid_argument("encode_series_block: " + std::to_string(n) +
                                " samples, expected 1 to " + std::to_string(kMaxBlockSamples));
  }
  for (const auto& c : block.columns) {
    if (c.size() != n) throw std::invalid_argument("encode_series_block: ragged columns");
  }
  CompressContext& ctx = context();
  EncodedSeriesBlock out;
  std::string header(kMagic);
  put_u32(header, static_cast<std::uint32_t>(n));
  header += static_cast<char>(kStoredSeriesColumns.size());
  std::string payloads, plain, packed;
  for (std::size_t s = 0; s < kStoredSeriesColumns.size(); ++s) {
    const ColumnWords words = s == 0 ? delta_words(block.steps, Transform::step_delta, 0)
                                     : value_words(block, s - 1, atoms);
    shuffle(words.words, plain);
    packed.resize(ZSTD_compressBound(plain.size()));
    const std::size_t size = ZSTD_compressCCtx(ctx.cctx, packed.data(), packed.size(), plain.data(),
                                               plain.size(), level);
    if (ZSTD_isError(size)) {
      throw std::runtime_error(column_name(s) + ": zstd: " + ZSTD_getErrorName(size));
    }
    header += static_cast<char>(words.transform);
    put_i64(header, words.parameter);
    put_u32(header, static_cast<std::uint32_t>(size));
    payloads.append(packed.data(), size);
    out.column_bytes[s] = size + kColumnHeader;
  }
  out.column_bytes[0] += kMagic.size() + 5;
  out.bytes = std::move(header) + payloads;
  return out;
}

std::size_t series_block_samples(std::string_view bytes) {
  if (bytes.size() < kMagic.size() + 5 || bytes.substr(0, kMagic.size()) != kMagic) {
    throw SeriesCodecError("series block: not a block (bad magic or shorter than its header)");
  }
  const std::size_t n = get_le(bytes, kMagic.size(), 4);
  if (n == 0 || n > kMaxBlockSamples) {
    throw SeriesCodecError("series block: " + std::to_string(n) + " samples, expected 1 to " +
                           std::to_string(kMaxBlockSamples));
  }
  if (static_cast<unsigned char>(bytes[kMagic.size() + 4]) != kStoredSeriesColumns.size()) {
    throw SeriesCodecError(
        "series block: " + std::to_string(static_cast<unsigned char>(bytes[kMagic.size() + 4])) +
        " columns, expected " + std::to_string(kStoredSeriesColumns.size()));
  }
  return n;
}

void decode_series_block(std::string_view bytes, SeriesBlock& out, StoredColumnMask wanted) {
  const std::size_t n = series_block_samples(bytes);
  auto bit = [](std::size_t value_column) { return StoredColumnMask{1} << (value_column + 1); };
  wanted |= 1;  // step
  if ((wanted & bit(kPhi)) != 0) wanted |= bit(kLx) | bit(kLy) | bit(kLz);
  if ((wanted & bit(kFabricZz)) != 0) wanted |= bit(kFabricXx) | bit(kFabricYy);
  const std::size_t columns = kStoredSeriesColumns.size();
  std::size_t at = kMagic.size() + 5;
  const std::size_t headers_end = at + columns * kColumnHeader;
  if (bytes.size() < headers_end) throw SeriesCodecError("series block: truncated column table");
  CompressContext& ctx = context();
  std::size_t payload = headers_end;
  std::string plain;
  std::vector<std::uint64_t> words;
  std::array<Transform, kStoredSeriesColumns.size()> transforms{};
  out.clear();
  for (std::size_t s = 0; s < columns; ++s, at += kColumnHeader) {
    const auto transform = static_cast<Transform>(static_cast<unsigned char>(bytes[at]));
    const auto parameter = static_cast<std::int64_t>(get_le(bytes, at + 1, 8));
    const std::size_t size = get_le(bytes, at + 9, 4);
    if (size > bytes.size() - payload) {
      throw SeriesCodecError(column_name(s) + ": payload of " + std::to_string(size) +
                             " bytes runs past the block's end");
    }
    const std::string_view frame = bytes.substr(payload, size);
    payload += size;
    transforms[s] = transform;
    if ((wanted & (StoredColumnMask{1} << s)) == 0) continue;
    const unsigned long long content = ZSTD_getFrameContentSize(frame.data(), frame.size());
    if (content != n * 8) {
      throw SeriesCodecError(column_name(s) + ": zstd frame of " +
                             (ZSTD_isError(content) || content == ZSTD_CONTENTSIZE_UNKNOWN
                                  ? std::string("unknown size")
                                  : std::to_string(content) + " bytes") +
                             ", expected " + std::to_string(n * 8));
    }
    plain.resize(n * 8);
    const std::size_t got =
        ZSTD_decompressDCtx(ctx.dctx, plain.data(), plain.size(), frame.data(), frame.size());
    if (ZSTD_isError(got) || got != n * 8) {
      throw SeriesCodecError(column_name(s) + ": zstd: " +
                             (ZSTD_isError(got) ? ZSTD_getErrorName(got) : "short frame"));
    }
    unshuffle(plain, words);
    const bool allowed =
        s == 0 ? transform == Transform::step_delta
               : (transform == Transform::xor_previous ||
                  (s - 1 == kPhi && transform == Transform::xor_phi_volume) ||
                  (s - 1 == kFabricZz && transform == Transform::xor_trace_free) ||
                  (s - 1 == kZ && transform == Transform::count_over_atoms && parameter > 0));
    if (!allowed) {
      throw SeriesCodecError(column_name(s) + ": unknown transform " +
                             std::to_string(static_cast<int>(transform)));
    }
    if (transform == Transform::step_delta || transform == Transform::count_over_atoms) {
      std::vector<std::int64_t> values(n);
      std::uint64_t running = 0;
      for (std::size_t i = 0; i < n; ++i) {
        running += static_cast<std::uint64_t>(unzigzag(words[i]));
        values[i] = static_cast<std::int64_t>(running);
      }
      if (s == 0) {
        out.steps = std::move(values);
      } else {
        auto& column = out.columns[s - 1];
        column.resize(n);
        const auto a = static_cast<double>(parameter);
        for (std::size_t i = 0; i < n; ++i) column[i] = static_cast<double>(values[i]) / a;
      }
      continue;
    }
    auto& column = out.columns[s - 1];
    column.resize(n);
    // Predicted columns are resolved below, once the columns they depend on are decoded.
    if (transform != Transform::xor_previous) {
      for (std::size_t i = 0; i < n; ++i) column[i] = from_bits(words[i]);
      continue;
    }
    std::uint64_t previous = 0;
    for (std::size_t i = 0; i < n; ++i) {
      previous ^= words[i];
      column[i] = from_bits(previous);
    }
  }
  if (payload != bytes.size()) {
    throw SeriesCodecError("series block: " + std::to_string(bytes.size() - payload) +
                           " bytes after the last column");
  }
  if (transforms[kFabricZz + 1] == Transform::xor_trace_free && !out.columns[kFabricZz].empty()) {
    auto& zz = out.columns[kFabricZz];
    for (std::size_t i = 0; i < n; ++i) {
      zz[i] = from_bits(bits(zz[i]) ^ bits(trace_free_prediction(out, i)));
    }
  }
  if (transforms[kPhi + 1] == Transform::xor_phi_volume && !out.columns[kPhi].empty()) {
    auto& phi = out.columns[kPhi];
    for (std::size_t i = 1; i < n; ++i) {
      phi[i] = from_bits(bits(phi[i]) ^ bits(phi_prediction(out, i)));
    }
  }
}

}  // namespace rheo
