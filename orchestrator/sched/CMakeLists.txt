# sched: the scheduler (pure), the local executor (Boost.Process) and the runner behind `run`.
target_sources(rheo_core PRIVATE
  scheduler.cpp
)
target_sources(rheo_core PRIVATE local_executor.cpp)
target_sources(rheo_core PRIVATE runner.cpp placement_driver.cpp cost_model.cpp)
# A rheosweep run from the build tree finds the worker built beside it (installed copies find
# their sibling in bin/ first).
set_source_files_properties(runner.cpp TARGET_DIRECTORY rheo_core PROPERTIES
  COMPILE_DEFINITIONS "RHEO_BUILD_TREE_WORKER=\"$<TARGET_FILE:rheosweep-worker>\"")
