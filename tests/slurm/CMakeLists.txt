# tests for the Slurm executor: settings parsing (no Slurm needed) and a real one-node Slurm
# started by scripts/slurm-up.sh (as root). Without root and without a running Slurm the Slurm
# tests skip, unless CI=true or RHEO_REQUIRE_SLURM=1, where they fail.
add_executable(slurm_tests test_slurm_settings.cpp test_slurm_executor.cpp)
target_link_libraries(slurm_tests PRIVATE rheo_core GTest::gtest_main rheo_warnings)
target_compile_definitions(slurm_tests PRIVATE
  RHEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RHEO_TEST_WORKER="${CMAKE_CURRENT_SOURCE_DIR}/protocol-worker.sh"
  RHEO_REAL_WORKER="$<TARGET_FILE:rheosweep-worker>")
add_dependencies(slurm_tests rheosweep-worker)

# One Slurm for the whole ctest run: started before the first Slurm test, stopped after the
# last (only if the fixture started it). Run directly, slurm_tests starts and stops its own.
set(slurm_state_dir ${CMAKE_CURRENT_BINARY_DIR}/slurm-state)
add_test(NAME slurm_up COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm-fixture.sh up ${slurm_state_dir})
add_test(NAME slurm_down COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm-fixture.sh down ${slurm_state_dir})
set_tests_properties(slurm_up PROPERTIES FIXTURES_SETUP slurm RESOURCE_LOCK slurm TIMEOUT 180)
set_tests_properties(slurm_down PROPERTIES FIXTURES_CLEANUP slurm RESOURCE_LOCK slurm TIMEOUT 60)
gtest_discover_tests(slurm_tests DISCOVERY_TIMEOUT 60
  PROPERTIES FIXTURES_REQUIRED slurm RESOURCE_LOCK slurm TIMEOUT 180)

# `rheosweep run --backend slurm` end to end: the real rheosweep, the fake worker as the Slurm
# jobs' worker, the same one-node Slurm (a small campaign; SIGKILLed orchestrator restarted;
# scancel retried).
add_executable(slurm_run_tests test_run_slurm.cpp)
target_link_libraries(slurm_run_tests PRIVATE rheo_core rheo_test_support GTest::gtest_main
                                              rheo_warnings)
target_compile_definitions(slurm_run_tests PRIVATE
  RHEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RHEOSWEEP_EXE="$<TARGET_FILE:rheosweep>"
  RHEO_FAKE_WORKER="$<TARGET_FILE:rheosweep-fake-worker>")
add_dependencies(slurm_run_tests rheosweep rheosweep-fake-worker)
gtest_discover_tests(slurm_run_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX slurm_run.
  PROPERTIES FIXTURES_REQUIRED slurm RESOURCE_LOCK slurm TIMEOUT 180)

# The batch scripts rendered from their templates (no Slurm needed: in the default test run).
add_executable(batch_script_tests test_batch_scripts.cpp)
target_include_directories(batch_script_tests PRIVATE ${PROJECT_SOURCE_DIR}/orchestrator/slurm)
target_link_libraries(batch_script_tests PRIVATE rheo_core GTest::gtest_main rheo_warnings)
gtest_discover_tests(batch_script_tests DISCOVERY_TIMEOUT 60)
