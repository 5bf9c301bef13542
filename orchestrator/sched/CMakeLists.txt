# sched: the scheduler (pure: an injected Executor, Sink and Clock; no I/O of its own).
target_sources(rheo_core PRIVATE scheduler.cpp attempt_outcome.cpp)
# placement (target-I probes, arrest boundary) against the Store, and the cost model.
target_sources(rheo_core PRIVATE placement_driver.cpp cost_model.cpp)
