// Backend settings, Slurm time syntax and the meaning of Slurm job states.
#include <algorithm>
#include <array>
#include <charconv>
#include <cstdio>
#include <limits>
#include <set>
#include <stdexcept>
#include <string_view>

#include "rheo/slurm_executor.hpp"

namespace rheo {
namespace {

const SlurmSizeClass& default_size_class() {
  static const SlurmSizeClass fallback{std::numeric_limits<std::int64_t>::max(), "01:00:00", 1, 1};
  return fallback;
}

std::int64_t parse_count(std::string_view text, const std::string& whole) {
  std::int64_t value = 0;
  const auto* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end || value < 0)
    throw std::invalid_argument("not a Slurm time limit: \"" + whole +
                                "\" (expected MM, HH:MM:SS or D-HH:MM:SS)");
  return value;
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const auto at = text.find(separator, start);
    parts.push_back(text.substr(start, at == std::string_view::npos ? at : at - start));
    if (at == std::string_view::npos) break;
    start = at + 1;
  }
  return parts;
}

[[noreturn]] void bad(const std::string& where, const std::string& message) {
  throw std::invalid_argument(where + ": " + message);
}

std::string describe(const nlohmann::json& value) {
  return value.dump();
}

std::string require_string(const nlohmann::json& value, const std::string& where) {
  if (!value.is_string()) bad(where, "must be a string, found " + describe(value));
  return value.get<std::string>();
}

double require_number(const nlohmann::json& value, const std::string& where, double min) {
  if (!value.is_number()) bad(where, "must be a number, found " + describe(value));
  const double number = value.get<double>();
  if (number < min) bad(where, "must be >= " + std::to_string(min) + ", found " + describe(value));
  return number;
}

std::int64_t require_integer(const nlohmann::json& value, const std::string& where,
                             std::int64_t min) {
  if (!value.is_number_integer()) bad(where, "must be an integer, found " + describe(value));
  const auto number = value.get<std::int64_t>();
  if (number < min) bad(where, "must be >= " + std::to_string(min) + ", found " + describe(value));
  return number;
}

std::vector<std::string> require_strings(const nlohmann::json& value, const std::string& where) {
  if (!value.is_array()) bad(where, "must be an array of strings, found " + describe(value));
  std::vector<std::string> strings;
  for (std::size_t i = 0; i < value.size(); ++i)
    strings.push_back(require_string(value[i], where + "/" + std::to_string(i)));
  return strings;
}

void reject_unknown_keys(const nlohmann::json& object, const std::set<std::string>& known,
                         const std::string& where) {
  for (const auto& [key, value] : object.items()) {
    if (known.count(key) != 0) continue;
    std::string names;
    for (const auto& name : known) names += (names.empty() ? "" : ", ") + name;
    bad(where + "/" + key, "unknown setting (known: " + names + ")");
  }
}

SlurmSizeClass size_class_from_json(const nlohmann::json& doc, const std::string& where) {
  if (!doc.is_object()) bad(where, "must be an object, found " + describe(doc));
  reject_unknown_keys(doc, {"max_N", "time_limit", "cores", "mpi_ranks"}, where);
  SlurmSizeClass size_class;
  if (!doc.contains("max_N")) bad(where, "max_N is required");
  size_class.max_N = require_integer(doc["max_N"], where + "/max_N", 1);
  if (doc.contains("time_limit")) {
    const auto& limit = doc["time_limit"];
    if (limit.is_number_integer()) {  // Slurm's convention: a bare number is minutes
      size_class.time_limit =
          format_slurm_time(std::chrono::minutes(require_integer(limit, where + "/time_limit", 1)));
    } else {
      size_class.time_limit = require_string(limit, where + "/time_limit");
      try {
        if (parse_slurm_time(size_class.time_limit).count() <= 0)
          bad(where + "/time_limit", "must be longer than 0, found " + describe(limit));
      } catch (const std::invalid_argument& error) {
        bad(where + "/time_limit", error.what());
      }
    }
  }
  if (doc.contains("mpi_ranks"))
    size_class.mpi_ranks =
        static_cast<int>(require_integer(doc["mpi_ranks"], where + "/mpi_ranks", 1));
  size_class.cores = size_class.mpi_ranks;
  if (doc.contains("cores"))
    size_class.cores = static_cast<int>(require_integer(doc["cores"], where + "/cores", 1));
  if (size_class.cores < size_class.mpi_ranks)
    bad(where + "/cores", "must be >= mpi_ranks (" + std::to_string(size_class.mpi_ranks) +
                              "), found " + std::to_string(size_class.cores));
  return size_class;
}

}  // namespace

std::chrono::seconds parse_slurm_time(const std::string& text) {
  std::string_view rest = text;
  std::int64_t days = 0;
  const bool has_days = rest.find('-') != std::string_view::npos;
  if (has_days) {
    const auto dash = rest.find('-');
    days = parse_count(rest.substr(0, dash), text);
    rest = rest.substr(dash + 1);
  }
  const auto parts = split(rest, ':');
  if (parts.size() > 3) parse_count("x", text);
  std::array<std::int64_t, 3> values{0, 0, 0};
  for (std::size_t i = 0; i < parts.size(); ++i) values[i] = parse_count(parts[i], text);
  std::array<std::int64_t, 3> hms{0, 0, 0};  // hours, minutes, seconds
  if (has_days || parts.size() == 3)         // D-HH[:MM[:SS]], HH:MM:SS
    hms = values;
  else  // MM, MM:SS
    hms = {0, values[0], values[1]};
  return std::chrono::seconds(((days * 24 + hms[0]) * 60 + hms[1]) * 60 + hms[2]);
}

std::string format_slurm_time(std::chrono::seconds limit) {
  std::int64_t minutes = (limit.count() + 59) / 60;
  const std::int64_t days = minutes / (24 * 60);
  minutes -= days * 24 * 60;
  char text[64];
  if (days > 0)
    std::snprintf(text, sizeof text, "%lld-%02lld:%02lld:00", static_cast<long long>(days),
                  static_cast<long long>(minutes / 60), static_cast<long long>(minutes % 60));
  else
    std::snprintf(text, sizeof text, "%02lld:%02lld:00", static_cast<long long>(minutes / 60),
                  static_cast<long long>(minutes % 60));
  return text;
}

const SlurmSizeClass& SlurmSettings::size_class_for(std::int64_t N) const {
  if (size_classes.empty()) return default_size_class();
  for (const auto& size_class : size_classes)
    if (N <= size_class.max_N) return size_class;
  return size_classes.back();
}

SlurmSettings slurm_settings_from_json(const nlohmann::json& backend) {
  std::string where = "backend";
  const nlohmann::json* doc = &backend;
  if (backend.is_object() && backend.contains("slurm")) {
    doc = &backend["slurm"];
    where = "backend/slurm";
  }
  SlurmSettings settings;
  if (doc->is_null()) return settings;
  if (!doc->is_object()) bad(where, "must be an object, found " + describe(*doc));
  reject_unknown_keys(
      *doc,
      {"partition", "account", "qos", "extra_sbatch", "pack_max_seconds", "max_array_size",
       "size_classes", "poll_interval_s", "checkpoint_signal_lead_s", "mpi_launcher",
       "max_queued_cores", "submissions_dir", "exit_file_grace_s", "pack_mode", "pack_slots",
       "pack_wait_s"},
      where);
  const auto& d = *doc;
  if (d.contains("partition"))
    settings.partition = require_string(d["partition"], where + "/partition");
  if (d.contains("account")) settings.account = require_string(d["account"], where + "/account");
  if (d.contains("qos")) settings.qos = require_string(d["qos"], where + "/qos");
  if (d.contains("extra_sbatch"))
    settings.extra_sbatch = require_strings(d["extra_sbatch"], where + "/extra_sbatch");
  for (std::size_t i = 0; i < settings.extra_sbatch.size(); ++i)
    if (settings.extra_sbatch[i].rfind("-", 0) != 0)
      bad(where + "/extra_sbatch/" + std::to_string(i),
          "must be an sbatch option starting with '-', found \"" + settings.extra_sbatch[i] + "\"");
  if (d.contains("pack_max_seconds"))
    settings.pack_max_seconds =
        require_integer(d["pack_max_seconds"], where + "/pack_max_seconds", 0);
  if (d.contains("pack_mode")) {
    settings.pack_mode = require_string(d["pack_mode"], where + "/pack_mode");
    if (settings.pack_mode != "array" && settings.pack_mode != "allocation")
      bad(where + "/pack_mode",
          "must be \"array\" or \"allocation\", found \"" + settings.pack_mode + "\"");
  }
  if (d.contains("pack_slots"))
    settings.pack_slots =
        static_cast<int>(require_integer(d["pack_slots"], where + "/pack_slots", 1));
  if (d.contains("pack_wait_s"))
    settings.pack_wait_s = require_number(d["pack_wait_s"], where + "/pack_wait_s", 0);
  if (d.contains("max_array_size"))
    settings.max_array_size = static_cast<std::size_t>(
        require_integer(d["max_array_size"], where + "/max_array_size", 1));
  if (d.contains("poll_interval_s"))
    settings.poll_interval_s =
        require_number(d["poll_interval_s"], where + "/poll_interval_s", 0.1);
  if (d.contains("checkpoint_signal_lead_s"))
    settings.checkpoint_signal_lead_s = static_cast<int>(
        require_integer(d["checkpoint_signal_lead_s"], where + "/checkpoint_signal_lead_s", 1));
  if (settings.checkpoint_signal_lead_s > 65535)
    bad(where + "/checkpoint_signal_lead_s", "must be <= 65535 (Slurm's limit), found " +
                                                 std::to_string(settings.checkpoint_signal_lead_s));
  if (d.contains("mpi_launcher")) {
    settings.mpi_launcher = require_strings(d["mpi_launcher"], where + "/mpi_launcher");
    if (settings.mpi_launcher.empty()) bad(where + "/mpi_launcher", "must not be empty");
  }
  if (d.contains("max_queued_cores"))
    settings.max_queued_cores =
        static_cast<int>(require_integer(d["max_queued_cores"], where + "/max_queued_cores", 0));
  if (d.contains("submissions_dir"))
    settings.submissions_dir = require_string(d["submissions_dir"], where + "/submissions_dir");
  if (d.contains("exit_file_grace_s"))
    settings.exit_file_grace_s =
        require_number(d["exit_file_grace_s"], where + "/exit_file_grace_s", 0);
  if (d.contains("size_classes")) {
    const auto& classes = d["size_classes"];
    if (!classes.is_array() || classes.empty())
      bad(where + "/size_classes", "must be a non-empty array, found " + describe(classes));
    for (std::size_t i = 0; i < classes.size(); ++i)
      settings.size_classes.push_back(
          size_class_from_json(classes[i], where + "/size_classes/" + std::to_string(i)));
    for (std::size_t i = 1; i < settings.size_classes.size(); ++i)
      if (settings.size_classes[i].max_N <= settings.size_classes[i - 1].max_N)
        bad(where + "/size_classes/" + std::to_string(i) + "/max_N",
            "must be larger than the previous class's (" +
                std::to_string(settings.size_classes[i - 1].max_N) + "), found " +
                std::to_string(settings.size_classes[i].max_N));
  }
  const auto lead = std::chrono::seconds(settings.checkpoint_signal_lead_s);
  for (std::size_t i = 0; i < settings.size_classes.size(); ++i) {
    const auto limit = parse_slurm_time(settings.size_classes[i].time_limit);
    if (lead >= limit)
      bad(where + "/checkpoint_signal_lead_s",
          "must be shorter than size_classes/" + std::to_string(i) + "/time_limit (" +
              settings.size_classes[i].time_limit + "), found " + std::to_string(lead.count()) +
              " s");
  }
  return settings;
}

bool is_terminal_slurm_state(const std::string& state) {
  static const std::set<std::string> live{"PENDING",      "RUNNING",  "CONFIGURING", "COMPLETING",
                                          "SUSPENDED",    "REQUEUED", "REQUEUE_FED", "REQUEUE_HOLD",
                                          "RESIZING",     "STOPPED",  "SIGNALING",   "STAGE_OUT",
                                          "RESV_DEL_HOLD"};
  return !state.empty() && live.count(state) == 0;
}

SlurmOutcome outcome_for_slurm_state(const std::string& state, const std::string& time_limit) {
  if (state == "TIMEOUT") return {"Slurm TIMEOUT (time limit " + time_limit + ")", true};
  if (state == "CANCELLED") return {"Slurm CANCELLED (scancel)", true};
  if (state == "PREEMPTED") return {"Slurm PREEMPTED", true};
  if (state == "NODE_FAIL") return {"Slurm NODE_FAIL (a node of the allocation failed)", true};
  if (state == "BOOT_FAIL") return {"Slurm BOOT_FAIL (the node did not boot)", true};
  if (state == "OUT_OF_MEMORY")
    return {"Slurm OUT_OF_MEMORY (raise --mem in extra_sbatch or use more cores)", false};
  if (state == "DEADLINE") return {"Slurm DEADLINE (the job's deadline passed)", false};
  if (state == "FAILED")
    return {"Slurm FAILED before the worker recorded an exit status (the batch script failed)",
            false};
  if (state == "COMPLETED") return {"Slurm COMPLETED but the worker recorded no exit status", true};
  if (state.empty())
    return {"Slurm job gone without a trace (not in squeue, scontrol, jobcomp or sacct)", true};
  return {"Slurm " + state, true};
}

}  // namespace rheo
