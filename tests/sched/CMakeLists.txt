# tests for sched. tests/fakes is added from here (the fake worker is only used by these tests).
add_subdirectory(${PROJECT_SOURCE_DIR}/tests/fakes ${CMAKE_BINARY_DIR}/tests/fakes)

# Scheduler unit tests: simulated executor, no processes, no sleeps.
add_executable(sched_tests test_scheduler.cpp test_prestart.cpp test_run_controls.cpp)
target_link_libraries(sched_tests PRIVATE rheo_core GTest::gtest_main rheo_warnings)
gtest_discover_tests(sched_tests DISCOVERY_TIMEOUT 60)

# LocalExecutor with real processes (the fake worker and /bin/sh one-liners).
add_executable(local_executor_tests test_local_executor.cpp)
target_link_libraries(local_executor_tests PRIVATE rheo_core rheo_test_support GTest::gtest_main
                                                   rheo_warnings)
target_compile_definitions(local_executor_tests PRIVATE
  RHEO_FAKE_WORKER="$<TARGET_FILE:rheosweep-fake-worker>")
add_dependencies(local_executor_tests rheosweep-fake-worker)
gtest_discover_tests(local_executor_tests DISCOVERY_TIMEOUT 60)

# `rheosweep` end to end with the fake worker and the real Store: outcomes, busy database,
# SIGINT/SIGTERM, the SIGKILL fault test, query/export/plan.
add_executable(run_tests test_run.cpp test_cli_text.cpp test_run_settings.cpp test_placement_run.cpp
  test_prestart_run.cpp)
target_link_libraries(run_tests PRIVATE rheo_core rheo_test_support GTest::gtest_main rheo_warnings)
target_compile_definitions(run_tests PRIVATE
  RHEOSWEEP_EXE="$<TARGET_FILE:rheosweep>"
  RHEO_FAKE_WORKER="$<TARGET_FILE:rheosweep-fake-worker>")
add_dependencies(run_tests rheosweep rheosweep-fake-worker)
gtest_discover_tests(run_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# End to end with the real LAMMPS worker (a tiny campaign, N = 300, a few thousand steps).
if(TARGET rheosweep-worker)
  add_executable(e2e_worker_tests test_e2e_worker.cpp)
  target_link_libraries(e2e_worker_tests PRIVATE rheo_core rheo_test_support GTest::gtest_main
                                                   rheo_warnings)
  target_compile_definitions(e2e_worker_tests PRIVATE
    RHEOSWEEP_EXE="$<TARGET_FILE:rheosweep>"
    RHEOSWEEP_WORKER_EXE="$<TARGET_FILE:rheosweep-worker>"
    RHEO_FAKE_WORKER="$<TARGET_FILE:rheosweep-fake-worker>")
  add_dependencies(e2e_worker_tests rheosweep rheosweep-worker)
  gtest_discover_tests(e2e_worker_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# Hostile input (issue 8): tampered campaigns, databases and job directories, misbehaving
# workers (the fake worker and shell scripts); docs/cli.md "Failure behaviour".
add_executable(hostile_tests test_hostile.cpp)
target_link_libraries(hostile_tests PRIVATE rheo_core rheo_test_support GTest::gtest_main rheo_warnings)
target_compile_definitions(hostile_tests PRIVATE
  RHEOSWEEP_EXE="$<TARGET_FILE:rheosweep>"
  RHEO_FAKE_WORKER="$<TARGET_FILE:rheosweep-fake-worker>")
add_dependencies(hostile_tests rheosweep rheosweep-fake-worker)
gtest_discover_tests(hostile_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 180)
