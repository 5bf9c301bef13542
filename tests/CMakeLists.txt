# Each area has its own test executable; all are registered with CTest (gtest_discover_tests).
add_subdirectory(common)
add_subdirectory(worker)
add_subdirectory(campaign)
add_subdirectory(store)
add_subdirectory(sched)
add_subdirectory(slurm)
add_subdirectory(analysis)
add_subdirectory(cli)
