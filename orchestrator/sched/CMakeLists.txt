# sched: the scheduler (pure: an injected Executor, Sink and Clock; no I/O of its own).
target_sources(rheo_core PRIVATE scheduler.cpp attempt_outcome.cpp)
