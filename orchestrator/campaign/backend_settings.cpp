// Backend settings (rheo/backend_settings.hpp): the one reader of a campaign's `backend`
// object, and the Slurm time syntax it needs.
#include "rheo/backend_settings.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <stdexcept>
#include <string_view>

#include "rheo/util/encode.hpp"

namespace rheo {
namespace {

// The documented ranges of the backend's numbers (docs/campaigns.md, "backend").
constexpr double kMaxSeconds = 366.0 * 86400;     // job_timeout_s, pack_max_seconds: a year
constexpr double kMaxRetryBackoffSeconds = 3600;  // as --retry-delay
constexpr double kMaxWaitSeconds = 86400;         // pack_wait_s, poll_interval_s, grace
constexpr std::int64_t kMaxArraySize = 4000001;   // Slurm's own MaxArraySize limit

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

std::string describe(const nlohmann::json& value) {
  std::string text = value.dump();
  constexpr std::size_t kMax = 60;
  if (text.size() > kMax) text = text.substr(0, kMax - 3) + "...";
  return text;
}

// Whole numbers print without a fraction ("0", not "0.0").
std::string number_text(double value) {
  if (std::abs(value) < 1e15 && value == std::floor(value)) {
    return std::to_string(static_cast<std::int64_t>(value));
  }
  return nlohmann::json(value).dump();
}

std::string join_keys(const std::set<std::string>& keys) {
  std::string names;
  for (const auto& name : keys) names += (names.empty() ? "" : ", ") + name;
  return names;
}

/// Reads typed values out of one JSON object, recording a problem instead of throwing, so
/// that a campaign with several mistakes hears of all of them.
class Reader {
 public:
  Reader(const nlohmann::json& object, std::string where, std::vector<SettingIssue>& issues)
      : object_(object), where_(std::move(where)), issues_(issues) {}

  const std::string& where() const { return where_; }
  std::string at(const std::string& key) const { return where_ + "/" + key; }
  void bad(const std::string& where, const std::string& message) {
    issues_.push_back({where, message});
  }
  bool has(const std::string& key) const { return object_.contains(key); }
  const nlohmann::json& value(const std::string& key) const { return object_.at(key); }

  void reject_unknown_keys(const std::set<std::string>& known) {
    for (const auto& [key, value] : object_.items()) {
      if (known.count(key) == 0) bad(at(key), "unknown setting (known: " + join_keys(known) + ")");
    }
  }
  std::optional<std::string> string(const std::string& key) {
    if (!has(key)) return std::nullopt;
    const auto& v = value(key);
    if (!v.is_string() || v.get<std::string>().empty()) {
      bad(at(key), "must be a non-empty string, found " + describe(v));
      return std::nullopt;
    }
    // Settings become #SBATCH lines and command words: a line break would end the line.
    if (auto problem = util::control_character_problem(v.get_ref<const std::string&>())) {
      bad(at(key), *problem);
      return std::nullopt;
    }
    return v.get<std::string>();
  }
  std::optional<std::vector<std::string>> strings(const std::string& key) {
    if (!has(key)) return std::nullopt;
    const auto& v = value(key);
    bool ok = v.is_array();
    for (std::size_t i = 0; ok && i < v.size(); ++i) ok = v[i].is_string();
    if (!ok) {
      bad(at(key), "must be an array of strings, found " + describe(v));
      return std::nullopt;
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (auto problem = util::control_character_problem(v[i].get_ref<const std::string&>())) {
        bad(at(key + "/" + std::to_string(i)), *problem);
        ok = false;
      }
    }
    if (!ok) return std::nullopt;
    return v.get<std::vector<std::string>>();
  }
  /// A number in [MIN, MAX] ((MIN, MAX] when EXCLUSIVE): every number has a documented range
  /// (docs/campaigns.md), so none overflows a clock or a counter further on.
  std::optional<double> number(const std::string& key, double min, double max,
                               bool exclusive = false) {
    if (!has(key)) return std::nullopt;
    const auto& v = value(key);
    if (!v.is_number()) {
      bad(at(key), "must be a number, found " + describe(v));
      return std::nullopt;
    }
    const double number = v.get<double>();
    if (exclusive ? !(number > min) : !(number >= min)) {
      bad(at(key), std::string(exclusive ? "must be > " : "must be >= ") + number_text(min) +
                       ", found " + describe(v));
      return std::nullopt;
    }
    if (!(number <= max)) {
      bad(at(key), "must be <= " + number_text(max) + ", found " + describe(v));
      return std::nullopt;
    }
    return number;
  }
  /// A whole number (1000 or 1e3) in [MIN, MAX].
  std::optional<std::int64_t> integer(const std::string& key, std::int64_t min,
                                      std::int64_t max = std::numeric_limits<std::int64_t>::max()) {
    if (!has(key)) return std::nullopt;
    const auto& v = value(key);
    const bool whole =
        v.is_number_integer() || (v.is_number_float() && std::abs(v.get<double>()) < 9e15 &&
                                  v.get<double>() == std::floor(v.get<double>()));
    if (!whole) {
      bad(at(key), "must be a whole number, found " + describe(v));
      return std::nullopt;
    }
    const auto number =
        v.is_number_integer() ? v.get<std::int64_t>() : static_cast<std::int64_t>(v.get<double>());
    if (number < min || number > max) {
      bad(at(key), number < min ? "must be >= " + std::to_string(min) + ", found " + describe(v)
                                : "must be <= " + std::to_string(max) + ", found " + describe(v));
      return std::nullopt;
    }
    return number;
  }

 private:
  const nlohmann::json& object_;
  std::string where_;
  std::vector<SettingIssue>& issues_;
};

/// A Reader for the object at KEY of PARENT, or nullptr (with an issue) if it is no object.
std::optional<Reader> object_reader(const nlohmann::json& doc, const std::string& where,
                                    std::vector<SettingIssue>& issues) {
  if (!doc.is_object()) {
    issues.push_back({where, "must be an object, found " + describe(doc)});
    return std::nullopt;
  }
  return Reader(doc, where, issues);
}

LocalSettings read_local(const nlohmann::json& doc, const std::string& where,
                         std::vector<SettingIssue>& issues) {
  LocalSettings local;
  auto r = object_reader(doc, where, issues);
  if (!r) return local;
  r->reject_unknown_keys({"job_timeout_s", "max_attempts", "retry_backoff_s"});
  if (auto s = r->number("job_timeout_s", 0, kMaxSeconds, true)) {
    local.job_timeout = std::chrono::seconds(static_cast<std::int64_t>(std::ceil(*s)));
  }
  if (auto n = r->integer("max_attempts", 1, 100)) local.max_attempts = static_cast<int>(*n);
  if (auto s = r->number("retry_backoff_s", 0, kMaxRetryBackoffSeconds)) {
    local.retry_backoff = std::chrono::milliseconds(std::llround(*s * 1000.0));
  }
  return local;
}

std::optional<SlurmSizeClass> read_size_class(const nlohmann::json& doc, const std::string& where,
                                              std::vector<SettingIssue>& issues) {
  auto r = object_reader(doc, where, issues);
  if (!r) return std::nullopt;
  const std::size_t before = issues.size();
  r->reject_unknown_keys({"max_N", "time_limit", "cores", "mpi_ranks"});
  SlurmSizeClass size_class;
  if (!r->has("max_N")) r->bad(where, "max_N is required");
  if (auto n = r->integer("max_N", 1, 1000000000)) size_class.max_N = *n;
  if (r->has("time_limit")) {
    const auto& limit = r->value("time_limit");
    if (limit.is_number_integer() && limit.get<std::int64_t>() > 0) {
      // Slurm's convention: a bare number is minutes.
      size_class.time_limit = format_slurm_time(std::chrono::minutes(limit.get<std::int64_t>()));
    } else if (limit.is_string()) {
      size_class.time_limit = limit.get<std::string>();
      try {
        if (parse_slurm_time(size_class.time_limit).count() <= 0) {
          r->bad(r->at("time_limit"), "must be longer than 0, found " + describe(limit));
        }
      } catch (const std::invalid_argument& error) {
        r->bad(r->at("time_limit"), error.what());
      }
    } else {
      r->bad(r->at("time_limit"),
             "must be a Slurm time limit ([D-]HH:MM:SS), found " + describe(limit));
    }
  }
  if (auto n = r->integer("mpi_ranks", 1, 100000)) size_class.mpi_ranks = static_cast<int>(*n);
  size_class.cores = size_class.mpi_ranks;
  if (auto n = r->integer("cores", 1, 100000)) size_class.cores = static_cast<int>(*n);
  if (r->has("cores") && size_class.mpi_ranks > size_class.cores) {
    r->bad(r->at("mpi_ranks"), "must be <= cores (" + std::to_string(size_class.cores) +
                                   "), found " + std::to_string(size_class.mpi_ranks));
  }
  if (issues.size() != before) return std::nullopt;
  return size_class;
}

SlurmSettings read_slurm(const nlohmann::json& doc, const std::string& where,
                         std::vector<SettingIssue>& issues) {
  SlurmSettings settings;
  auto r = object_reader(doc, where, issues);
  if (!r) return settings;
  r->reject_unknown_keys({"partition", "account", "qos", "extra_sbatch", "pack_max_seconds",
                          "max_array_size", "size_classes", "poll_interval_s",
                          "checkpoint_signal_lead_s", "mpi_launcher", "max_queued_cores",
                          "submissions_dir", "exit_file_grace_s", "pack_mode", "pack_slots",
                          "pack_wait_s"});
  if (auto v = r->string("partition")) settings.partition = *v;
  if (auto v = r->string("account")) settings.account = *v;
  if (auto v = r->string("qos")) settings.qos = *v;
  if (auto v = r->strings("extra_sbatch")) {
    settings.extra_sbatch = *v;
    for (std::size_t i = 0; i < v->size(); ++i) {
      if ((*v)[i].rfind('-', 0) != 0) {
        r->bad(r->at("extra_sbatch/" + std::to_string(i)),
               "must be an sbatch option starting with '-', found \"" + (*v)[i] + "\"");
      }
    }
  }
  if (auto v = r->integer("pack_max_seconds", 0, static_cast<std::int64_t>(kMaxSeconds)))
    settings.pack_max_seconds = *v;
  if (auto v = r->string("pack_mode")) {
    if (*v == "array" || *v == "allocation") {
      settings.pack_mode = *v;
    } else {
      r->bad(r->at("pack_mode"), "must be \"array\" or \"allocation\", found \"" + *v + "\"");
    }
  }
  if (auto v = r->integer("pack_slots", 1, 100000)) settings.pack_slots = static_cast<int>(*v);
  if (auto v = r->number("pack_wait_s", 0, kMaxWaitSeconds)) settings.pack_wait_s = *v;
  if (auto v = r->integer("max_array_size", 1, kMaxArraySize)) {
    settings.max_array_size = static_cast<std::size_t>(*v);
  }
  if (auto v = r->number("poll_interval_s", 0.1, kMaxWaitSeconds)) settings.poll_interval_s = *v;
  if (auto v = r->integer("checkpoint_signal_lead_s", 1, 65535)) {
    settings.checkpoint_signal_lead_s = static_cast<int>(*v);
  }
  if (auto v = r->strings("mpi_launcher")) {
    if (v->empty()) {
      r->bad(r->at("mpi_launcher"), "must not be empty");
    } else {
      settings.mpi_launcher = *v;
    }
  }
  if (auto v = r->integer("max_queued_cores", 0, 100000000)) {
    settings.max_queued_cores = static_cast<int>(*v);
  }
  if (auto v = r->string("submissions_dir")) settings.submissions_dir = *v;
  if (auto v = r->number("exit_file_grace_s", 0, kMaxWaitSeconds)) settings.exit_file_grace_s = *v;
  if (r->has("size_classes")) {
    const auto& classes = r->value("size_classes");
    if (!classes.is_array() || classes.empty()) {
      r->bad(r->at("size_classes"), "must be a non-empty array, found " + describe(classes));
    } else {
      bool all_read = true;
      for (std::size_t i = 0; i < classes.size(); ++i) {
        const std::string at = r->at("size_classes/" + std::to_string(i));
        auto size_class = read_size_class(classes[i], at, issues);
        if (!size_class) {
          all_read = false;
          continue;
        }
        if (!settings.size_classes.empty() &&
            size_class->max_N <= settings.size_classes.back().max_N) {
          r->bad(at + "/max_N", "must be > max_N of the previous class (" +
                                    std::to_string(settings.size_classes.back().max_N) +
                                    "), found " + describe(classes[i].at("max_N")));
          all_read = false;
          continue;
        }
        settings.size_classes.push_back(*size_class);
      }
      if (!all_read) settings.size_classes.clear();
    }
  }
  const auto lead = std::chrono::seconds(settings.checkpoint_signal_lead_s);
  for (std::size_t i = 0; i < settings.size_classes.size(); ++i) {
    const auto limit = parse_slurm_time(settings.size_classes[i].time_limit);
    if (lead >= limit) {
      r->bad(r->at("checkpoint_signal_lead_s"),
             "must be shorter than size_classes/" + std::to_string(i) + "/time_limit (" +
                 settings.size_classes[i].time_limit + "), found " + std::to_string(lead.count()) +
                 " s");
    }
  }
  return settings;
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
  constexpr std::int64_t kMinutesPerDay = std::int64_t{24} * 60;
  const std::int64_t days = minutes / kMinutesPerDay;
  minutes -= days * kMinutesPerDay;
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

BackendSettingsError::BackendSettingsError(std::vector<SettingIssue> issues)
    : std::invalid_argument([&] {
        std::string text;
        for (const auto& issue : issues) {
          text += (text.empty() ? "" : "\n") + issue.where + ": " + issue.message;
        }
        return text;
      }()),
      issues_(std::move(issues)) {}

BackendSettings read_backend_settings(const nlohmann::json& backend,
                                      std::vector<SettingIssue>& issues) {
  BackendSettings settings;
  if (backend.is_null()) return settings;
  auto r = object_reader(backend, "/backend", issues);
  if (!r) return settings;
  r->reject_unknown_keys({"local", "slurm"});
  if (r->has("local")) settings.local = read_local(r->value("local"), r->at("local"), issues);
  if (r->has("slurm")) settings.slurm = read_slurm(r->value("slurm"), r->at("slurm"), issues);
  return settings;
}

BackendSettings backend_settings_from_json(const nlohmann::json& backend) {
  std::vector<SettingIssue> issues;
  BackendSettings settings = read_backend_settings(backend, issues);
  if (!issues.empty()) throw BackendSettingsError(std::move(issues));
  return settings;
}

SlurmSettings slurm_settings_from_json(const nlohmann::json& backend) {
  if (backend.is_object() && !backend.contains("slurm") && !backend.contains("local") &&
      !backend.empty()) {
    return backend_settings_from_json({{"slurm", backend}}).slurm;  // the inner object itself
  }
  return backend_settings_from_json(backend).slurm;
}

std::optional<std::string> size_class_issue(const SlurmSettings& settings, std::int64_t N) {
  if (settings.size_classes.empty() || N <= settings.size_classes.back().max_N) return std::nullopt;
  return "must be <= the largest Slurm size class max_N (" +
         std::to_string(settings.size_classes.back().max_N) +
         " in /backend/slurm/size_classes), found " + std::to_string(N);
}

}  // namespace rheo
