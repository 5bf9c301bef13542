#pragma once
// How one attempt of a job ended: the scheduler decides it, the Store keeps it in
// `attempts.outcome` as the word of to_string (the one codec between the two).
#include <optional>
#include <string>
#include <string_view>

namespace rheo {

enum class AttemptOutcome {
  result,          ///< the worker reported a result (the job is finished, whatever its class)
  failed,          ///< deterministic failure: error event, bad spec
  crashed,         ///< transient: signal, exit without error event, exit 0 without result, io
  lost,            ///< transient: the executor lost the worker (node failure, ...)
  launch_failed,   ///< transient: the executor could not start it
  timeout,         ///< exceeded the per-job timeout and was stopped
  checkpointed,    ///< stopped on request after writing a checkpoint (exit 75)
  interrupted,     ///< stopped on request without a checkpoint
  invalid_result,  ///< the worker's result was refused (result_check, a malformed series)
};

/// The stored word: "result", "failed", "crashed", "lost", "launch_failed", "timeout",
/// "checkpointed", "interrupted", "invalid_result".
std::string to_string(AttemptOutcome outcome);

/// The outcome a stored word names; nullopt for any other text.
std::optional<AttemptOutcome> parse_attempt_outcome(std::string_view word);

/// Every stored word, comma-separated (for error messages).
std::string attempt_outcome_names();

}  // namespace rheo
