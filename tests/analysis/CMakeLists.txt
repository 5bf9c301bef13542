add_executable(analysis_tests test_power_law_fit.cpp test_fit_rheology.cpp test_format_fits.cpp
  test_rheology_plot.cpp)
target_link_libraries(analysis_tests PRIVATE rheo_core GTest::gtest_main rheo_warnings)
gtest_discover_tests(analysis_tests DISCOVERY_TIMEOUT 60)
