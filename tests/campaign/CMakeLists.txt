# tests for campaign: reading, diagnostics, layering, mu_ext values, validation messages,
# expansion, identity, the shipped campaigns.
add_executable(campaign_tests
  test_campaign_reading.cpp
  test_campaign_diagnostics.cpp
  test_campaign_layers.cpp
  test_campaign_mu_ext.cpp
  test_campaign_errors.cpp
  test_campaign_expansion.cpp
  test_campaign_identity.cpp
  test_shipped_campaigns.cpp
)
target_link_libraries(campaign_tests PRIVATE rheo_core GTest::gtest_main rheo_warnings)
# The internal headers of orchestrator/campaign, for the tests of its parts.
target_include_directories(campaign_tests PRIVATE ${PROJECT_SOURCE_DIR}/orchestrator/campaign)
target_compile_definitions(campaign_tests PRIVATE
  RHEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RHEO_CAMPAIGN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(campaign_tests DISCOVERY_TIMEOUT 60)
