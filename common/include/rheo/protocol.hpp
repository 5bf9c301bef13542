#pragma once
// The worker protocol: versioned JSON lines on the worker's stdout, one event per line.
// Specification: docs/worker-protocol.md; schema: schemas/worker-event.schema.json.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace rheo {

inline constexpr int kProtocolVersion = 1;

/// Worker exit codes (documented in docs/worker-protocol.md).
enum WorkerExit : int {
  kExitOk = 0,             ///< a `result` event was written (any classification)
  kExitFailed = 1,         ///< the run failed; an `error` event says why (LAMMPS error, NaN, ...)
  kExitBadSpec = 2,        ///< bad job specification or usage; nothing was written
  kExitCheckpointed = 75,  ///< stopped by SIGTERM/SIGINT after writing a checkpoint; resumable
  kExitNotStarted = 76,    ///< its start gate (--start-gate) closed without opening: nothing was
                           ///< written, no event printed; the job was never started
};

enum class EventType { hello, progress, checkpoint, result, error };

std::string_view to_string(EventType type);
std::optional<EventType> event_type_from_string(std::string_view name);

/// The `kind` of an `error` event (docs/worker-protocol.md, "error"); `unknown` for a kind this
/// orchestrator does not know (a newer or foreign worker).
enum class ErrorKind { spec, lammps, numeric, internal, io, checkpoint, unknown };

std::string_view to_string(ErrorKind kind);
/// The kind named NAME, or ErrorKind::unknown.
ErrorKind parse_error_kind(std::string_view name);

/// A decoded `error` event.
struct WorkerError {
  ErrorKind kind = ErrorKind::unknown;
  std::string kind_name;  ///< the kind as sent (words for messages; an unknown kind's only name)
  std::string message;
};

/// The `error` event BODY (decode_event_line has checked it has `kind` and `message`) as a
/// WorkerError: a kind or message that is not a string is taken as its JSON text. Never throws.
WorkerError decode_error_event(const nlohmann::json& body);

/// Builds {"v":1,"event":NAME} merged with FIELDS (an object) and serialises it to one line
/// without the trailing newline. Throws std::invalid_argument if FIELDS is not an object.
std::string encode_event(EventType type, const nlohmann::json& fields);

/// One parsed line of worker output.
struct ParsedEvent {
  EventType type;
  nlohmann::json body;  ///< the whole object, including "v" and "event"
};

/// The result of decoding one stdout line: either an event, or why the line is not one.
struct DecodedLine {
  std::optional<ParsedEvent> event;
  std::string error;  ///< set when !event: "not JSON", "unsupported protocol version 7", ...
};

/// Decodes one line (without its newline). Never throws. Checks: valid JSON object, "v" equal
/// to kProtocolVersion, a known "event", and the required fields of that event type.
DecodedLine decode_event_line(std::string_view line);

}  // namespace rheo
