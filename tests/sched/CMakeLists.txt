# tests for sched: scheduler unit tests (simulated executor, no processes, no sleeps).
add_executable(sched_tests test_scheduler.cpp)
target_link_libraries(sched_tests PRIVATE rheo_core GTest::gtest_main rheo_warnings)
gtest_discover_tests(sched_tests DISCOVERY_TIMEOUT 60)
