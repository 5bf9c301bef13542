# benchmarks: sched (run by hand; figures in docs/benchmarks.md, section "scheduler").
add_executable(bench_sched bench_sched.cpp)
target_link_libraries(bench_sched PRIVATE rheo_core rheo_warnings)
target_compile_definitions(bench_sched PRIVATE
  RHEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RHEOSWEEP_EXE="$<TARGET_FILE:rheosweep>"
  RHEO_FAKE_WORKER="$<TARGET_FILE:rheosweep-fake-worker>")
add_dependencies(bench_sched rheosweep rheosweep-fake-worker)
