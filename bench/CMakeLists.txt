# Benchmarks: run by hand, print their figures (docs/benchmarks.md).
add_subdirectory(worker)
add_subdirectory(store)
add_subdirectory(series)
add_subdirectory(sched)
add_subdirectory(slurm)
