# slurm executor
target_sources(rheo_core PRIVATE
  command.cpp
  slurm_states.cpp
  slurm_executor.cpp
)
