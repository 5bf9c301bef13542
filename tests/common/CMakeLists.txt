add_executable(common_tests test_protocol.cpp test_job_spec.cpp test_job_status.cpp test_util.cpp test_encode.cpp
  test_result_event.cpp test_result_check.cpp
  test_observables.cpp
  test_steady_state.cpp test_steady_estimator.cpp test_disturbance.cpp test_series_codec.cpp
  test_processes.cpp test_utc_time.cpp test_json_limits.cpp)
target_link_libraries(common_tests PRIVATE rheo_common rheo_test_support GTest::gtest_main rheo_warnings)
gtest_discover_tests(common_tests DISCOVERY_TIMEOUT 60)
