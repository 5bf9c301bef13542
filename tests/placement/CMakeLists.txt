# tests for placement: the probe decisions against a known flow rule, and the cost model.
add_executable(placement_tests test_placement.cpp test_cost_model.cpp)
target_link_libraries(placement_tests PRIVATE rheo_core GTest::gtest_main rheo_warnings)
gtest_discover_tests(placement_tests DISCOVERY_TIMEOUT 60)
