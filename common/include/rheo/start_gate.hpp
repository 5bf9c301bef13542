#pragma once
// The start gate of a worker (`--start-gate FD`, docs/worker-protocol.md): the orchestrator
// starts a worker before a slot frees, the worker does what writes nothing (argument parsing,
// dynamic loading, reading and checking JOB.json) and then waits on FD; the orchestrator writes
// one byte when the slot frees (the job starts) or closes FD (the job is not started: the worker
// exits kExitNotStarted having written nothing).
#include <optional>
#include <string_view>

namespace rheo {

/// The descriptor an executor that supports gated launches gives the worker as its gate
/// (Executor::supports_gated_launch); the scheduler passes `--start-gate 3`.
inline constexpr int kStartGateFd = 3;

/// The descriptor named by a `--start-gate` value: a decimal integer >= 0 that fits an int, with
/// nothing else; nullopt otherwise.
std::optional<int> parse_start_gate(std::string_view text);

/// Blocks until the gate FD opens (one byte read: true) or closes (end of file: false). A read
/// error other than EINTR is a closed gate too. Closes FD in every case, so that nothing the
/// worker starts inherits it.
bool wait_for_start_gate(int fd);

}  // namespace rheo
