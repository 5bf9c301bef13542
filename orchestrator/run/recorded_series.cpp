#include "recorded_series.hpp"

#include <spdlog/spdlog.h>
#include <zstd.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>
#include <vector>

#include "rheo/job_files.hpp"
#include "rheo/store.hpp"
#include "rheo/util/atomic_file.hpp"

namespace rheo {
namespace fs = std::filesystem;

namespace {

void compress_log(const fs::path& job_dir) {
  const fs::path log = job_dir / kLammpsLogFile;
  std::error_code ec;
  if (!fs::is_regular_file(log, ec)) return;
  std::ifstream in(log, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) {
    spdlog::warn("{}: cannot read it to compress it; left as it is", log.string());
    return;
  }
  std::string packed(ZSTD_compressBound(text.size()), '\0');
  const std::size_t size = ZSTD_compress(packed.data(), packed.size(), text.data(), text.size(), 9);
  if (ZSTD_isError(size)) {
    spdlog::warn("{}: zstd: {}; left as it is", log.string(), ZSTD_getErrorName(size));
    return;
  }
  packed.resize(size);
  try {
    util::write_file_atomically(job_dir / (std::string(kLammpsLogFile) + ".zst"), packed);
  } catch (const std::system_error& e) {
    spdlog::warn("{}: not compressed: {}", log.string(), e.what());
    return;
  }
  fs::remove(log, ec);
}

bool plain_file_name(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos;
}

/// The restart and half-step files a checkpoint JSON names (plain names only), or none when it
/// cannot be read.
std::vector<std::string> checkpoint_files(const fs::path& file) {
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec || size > (std::uintmax_t{64} << 20)) return {};
  std::ifstream in(file, std::ios::binary);
  const nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
  std::vector<std::string> names;
  if (!doc.is_object()) return names;
  for (const char* key : {"restart_file", "half_step_file"}) {
    if (auto it = doc.find(key); it != doc.end() && it->is_string()) {
      const std::string name = it->get<std::string>();
      if (plain_file_name(name)) names.push_back(name);
    }
  }
  return names;
}

/// A finished job never resumes: the older checkpoint generation (checkpoint.prev.json and the
/// files only it names), kept as a fallback for a resume, goes. The newest stays: the run's last
/// state, for whoever wants to start from it.
void remove_fallback_checkpoint(const fs::path& job_dir) {
  const fs::path previous = job_dir / kPreviousCheckpointStateFile;
  std::error_code ec;
  if (!fs::is_regular_file(previous, ec)) return;
  const std::vector<std::string> keep = checkpoint_files(job_dir / kCheckpointStateFile);
  if (keep.empty()) return;  // without a readable newest generation, keep the fallback
  for (const std::string& name : checkpoint_files(previous)) {
    if (std::find(keep.begin(), keep.end(), name) == keep.end()) fs::remove(job_dir / name, ec);
  }
  fs::remove(previous, ec);
}

}  // namespace

void retire_recorded_series(const fs::path& job_dir, const fs::path& series_file) {
  // Only a file of the job directory itself: a result naming another path removes nothing.
  const std::string name = series_file.string();
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) {
    spdlog::warn("{}: series file {:?} is not a file name in it; nothing removed", job_dir.string(),
                 name);
    return;
  }
  const fs::path series = job_dir / series_file;
  std::error_code ec;
  fs::remove(series, ec);
  if (ec)
    spdlog::warn("{}: stored in the database but not removed: {}", series.string(), ec.message());
  compress_log(job_dir);
  remove_fallback_checkpoint(job_dir);
}

int retire_leftover_series(const Store& store, std::int64_t campaign_id) {
  int tidied = 0;
  for (const RecordedSeries& r : store.recorded_series(campaign_id)) {
    const fs::path dir = r.job_dir;
    const fs::path series = dir / r.series_file;
    std::error_code ec;
    if (!fs::exists(series, ec)) continue;
    retire_recorded_series(dir, r.series_file);
    ++tidied;
  }
  return tidied;
}

}  // namespace rheo
