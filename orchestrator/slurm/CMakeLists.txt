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
# The batch scripts, as real shell scripts (scripts/*.sh), compiled into rheo_core.
rheo_embed_header(rheo_core slurm_scripts.hpp
  kSlurmWorkerWrapper ${CMAKE_CURRENT_SOURCE_DIR}/scripts/worker-wrapper.sh
  kSlurmBatchSingle ${CMAKE_CURRENT_SOURCE_DIR}/scripts/batch-single.sh
  kSlurmBatchArray ${CMAKE_CURRENT_SOURCE_DIR}/scripts/batch-array.sh
  kSlurmBatchAllocation ${CMAKE_CURRENT_SOURCE_DIR}/scripts/batch-allocation.sh)
