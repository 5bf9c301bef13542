# sched: the scheduler (pure), the local executor (Boost.Process) and the runner behind `run`.
target_sources(rheo_core PRIVATE
  scheduler.cpp
)
target_sources(rheo_core PRIVATE local_executor.cpp)
target_sources(rheo_core PRIVATE runner.cpp)
