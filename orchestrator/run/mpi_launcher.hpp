#pragma once
// The command prefix of a local job with more than one MPI rank (RunOptions::mpi_launcher with
// {ranks} substituted, its program looked up on PATH).
#include <string>
#include <vector>

#include "rheo/runner.hpp"

namespace rheo::run_detail {

/// The launcher prefix for a local MPI job of RANKS ranks. Throws RunError when the launcher
/// is not on PATH.
std::vector<std::string> mpi_launcher(const RunOptions& options, int ranks);

}  // namespace rheo::run_detail
