# benchmarks: worker (run by hand; see docs/benchmarks-worker.md and docs/validation.md)
add_executable(worker_lmp_input worker_lmp_input.cpp)
target_link_libraries(worker_lmp_input PRIVATE rheo_worker_lib rheo_warnings)
