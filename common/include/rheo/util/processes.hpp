#pragma once
// This machine's processes, read from Linux's /proc. Every function answers for the moment it
// reads: a process may end at any time, and one that is gone reads as "not there" (empty,
// false, nullopt), never as an error.
#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

namespace rheo::util {

/// The ids of the processes now listed in /proc (empty if /proc cannot be read).
std::vector<pid_t> list_processes();

/// PID's argument vector, or empty when it is gone, unreadable or a kernel thread.
std::vector<std::string> process_argv(pid_t pid);

/// True unless PID is gone or a zombie.
bool process_running(pid_t pid);

/// PID's parent, or 0 when unknown.
pid_t parent_process(pid_t pid);

/// The user owning PID, or nullopt when it is gone.
std::optional<uid_t> process_owner(pid_t pid);

/// True when PID (alive, not a zombie) runs the same executable file as this process.
bool runs_this_executable(pid_t pid);

}  // namespace rheo::util
