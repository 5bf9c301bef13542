#include "rheo/protocol.hpp"

#include <array>
#include <stdexcept>
#include <utility>

#include "rheo/json_limits.hpp"

namespace rheo {
namespace {

constexpr std::array<std::pair<EventType, std::string_view>, 5> kNames{{
    {EventType::hello, "hello"},
    {EventType::progress, "progress"},
    {EventType::checkpoint, "checkpoint"},
    {EventType::result, "result"},
    {EventType::error, "error"},
}};

constexpr std::array<std::pair<ErrorKind, std::string_view>, 6> kErrorKinds{{
    {ErrorKind::spec, "spec"},
    {ErrorKind::lammps, "lammps"},
    {ErrorKind::numeric, "numeric"},
    {ErrorKind::internal, "internal"},
    {ErrorKind::io, "io"},
    {ErrorKind::checkpoint, "checkpoint"},
}};

/// BODY[KEY] as text: a string as is, another value as JSON, "" when absent or null.
std::string field_text(const nlohmann::json& body, const char* key) {
  if (!body.is_object()) return "";
  const auto it = body.find(key);
  if (it == body.end() || it->is_null()) return "";
  if (it->is_string()) return it->get<std::string>();
  return it->dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// Required fields per event type (docs/worker-protocol.md).
std::vector<std::string_view> required_fields(EventType type) {
  switch (type) {
    case EventType::hello:
      return {"protocol", "worker", "lammps_version", "job_id"};
    case EventType::progress:
      return {"step", "strain", "phi", "I", "mu", "Z"};
    case EventType::checkpoint:
      return {"step", "file"};
    case EventType::result:
      return {"status", "steps", "converged", "stats", "series_file"};
    case EventType::error:
      return {"message", "kind"};
  }
  return {};
}

}  // namespace

std::string_view to_string(EventType type) {
  for (const auto& [t, name] : kNames) {
    if (t == type) return name;
  }
  return "unknown";
}

std::optional<EventType> event_type_from_string(std::string_view name) {
  for (const auto& [t, n] : kNames) {
    if (n == name) return t;
  }
  return std::nullopt;
}

std::string_view to_string(ErrorKind kind) {
  for (const auto& [k, name] : kErrorKinds) {
    if (k == kind) return name;
  }
  return "unknown";
}

ErrorKind parse_error_kind(std::string_view name) {
  for (const auto& [k, n] : kErrorKinds) {
    if (n == name) return k;
  }
  return ErrorKind::unknown;
}

WorkerError decode_error_event(const nlohmann::json& body) {
  WorkerError error;
  error.kind_name = field_text(body, "kind");
  error.kind = parse_error_kind(error.kind_name);
  error.message = field_text(body, "message");
  return error;
}

std::string encode_event(EventType type, const nlohmann::json& fields) {
  if (!fields.is_object()) throw std::invalid_argument("event fields must be a JSON object");
  nlohmann::json doc = {{"v", kProtocolVersion}, {"event", std::string(to_string(type))}};
  doc.update(fields);
  return doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

DecodedLine decode_event_line(std::string_view line) {
  DecodedLine out;
  if (json_depth_exceeded_at(line)) {
    out.error = "not JSON: " + json_depth_message();
    return out;
  }
  nlohmann::json doc = nlohmann::json::parse(line.begin(), line.end(), nullptr, false);
  if (doc.is_discarded()) {
    out.error = "not JSON";
    return out;
  }
  if (!doc.is_object()) {
    out.error = "not a JSON object";
    return out;
  }
  auto v = doc.find("v");
  if (v == doc.end() || !v->is_number_integer()) {
    out.error = "missing integer field \"v\"";
    return out;
  }
  if (v->get<int>() != kProtocolVersion) {
    out.error = "unsupported protocol version " + std::to_string(v->get<int>()) + " (expected " +
                std::to_string(kProtocolVersion) + ")";
    return out;
  }
  auto ev = doc.find("event");
  if (ev == doc.end() || !ev->is_string()) {
    out.error = "missing string field \"event\"";
    return out;
  }
  auto type = event_type_from_string(ev->get<std::string>());
  if (!type) {
    out.error = "unknown event \"" + ev->get<std::string>() + "\"";
    return out;
  }
  for (auto field : required_fields(*type)) {
    if (!doc.contains(std::string(field))) {
      out.error =
          "event \"" + ev->get<std::string>() + "\" lacks field \"" + std::string(field) + "\"";
      return out;
    }
  }
  out.event = ParsedEvent{*type, std::move(doc)};
  return out;
}

}  // namespace rheo
