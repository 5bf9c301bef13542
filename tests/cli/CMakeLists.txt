# cli_tests: what the CLI prints, from typed values (no database, no processes).
add_executable(cli_tests
  test_status_view.cpp
  test_plan_view.cpp
  test_placement_view.cpp
  test_remaining_cost.cpp
)
target_link_libraries(cli_tests PRIVATE rheo_cli GTest::gtest_main rheo_warnings)
gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60)
