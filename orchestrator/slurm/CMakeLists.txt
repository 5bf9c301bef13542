# slurm: the Slurm executor. slurm_impl.hpp is the index: which file holds which part.
target_sources(rheo_core PRIVATE
  batch_scripts.cpp
  command.cpp
  crash_recovery.cpp
  exit_wording.cpp
  final_state.cpp
  queue.cpp
  slurm_executor.cpp
  slurm_states.cpp
  slurm_text.cpp
  submission.cpp
)
