# benchmarks: slurm (needs a running Slurm; see docs/slurm.md for the figures)
add_executable(bench_slurm bench_slurm.cpp)
target_link_libraries(bench_slurm PRIVATE rheo_core rheo_warnings)
target_compile_definitions(bench_slurm PRIVATE
  RHEO_TEST_WORKER="${PROJECT_SOURCE_DIR}/tests/slurm/protocol-worker.sh")
