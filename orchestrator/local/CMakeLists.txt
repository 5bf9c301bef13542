# local: the local executor (workers as child processes of the orchestrator, Boost.Process).
target_sources(rheo_core PRIVATE local_executor.cpp)
