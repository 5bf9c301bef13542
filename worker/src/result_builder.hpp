#pragma once
// What a finished run reports: result.json and the `result` event, built by Run::finish (a
// shear run: rheo/run_analysis.hpp) and Run::finish_isotropic (rheo/jamming.hpp) in
// result_builder.cpp.
#include "rheo/result_event.hpp"
#include "rheo/run_analysis.hpp"

namespace rheo::worker {

/// Why the step loop of a shear run stopped, as the analysis takes it: the STATUS the run
/// monitor gave (arrested, box_guard) wins; otherwise CONVERGED or the step limit.
StopCause stop_cause_of(Classification status, bool converged);

}  // namespace rheo::worker
