# slurm executor
target_sources(rheo_core PRIVATE
  command.cpp
  slurm_settings.cpp
  slurm_executor.cpp
)
