// The meaning of Slurm job states for the scheduler (retry or not, and the words for it).
#include <set>
#include <string>

#include "rheo/slurm_executor.hpp"

namespace rheo {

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
