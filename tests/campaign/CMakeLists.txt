# tests for campaign: validation messages, expansion, identity, the shipped campaigns.
add_executable(campaign_tests
  test_campaign_errors.cpp
  test_campaign_expansion.cpp
  test_campaign_identity.cpp
  test_shipped_campaigns.cpp
  test_placement.cpp
)
target_link_libraries(campaign_tests PRIVATE rheo_core GTest::gtest_main rheo_warnings)
target_compile_definitions(campaign_tests PRIVATE
  RHEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RHEO_CAMPAIGN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(campaign_tests DISCOVERY_TIMEOUT 60)
