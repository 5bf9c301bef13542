add_executable(analysis_tests test_power_law_fit.cpp test_fit_rheology.cpp test_format_fits.cpp
  test_fit_columns.cpp test_cell_text.cpp test_gnuplot_script.cpp test_rheology_plot.cpp
  test_fluctuations.cpp test_report.cpp test_report_data.cpp test_report_folder.cpp
  test_report_figure.cpp test_report_tables.cpp test_report_page.cpp test_analysis_cli.cpp)
# The unit tests of the analysis' internal headers (orchestrator/analysis/*.hpp).
target_include_directories(analysis_tests PRIVATE ${PROJECT_SOURCE_DIR}/orchestrator/analysis)
target_link_libraries(analysis_tests PRIVATE rheo_core rheo_test_support SQLite::SQLite3 GTest::gtest_main
  rheo_warnings)
target_compile_definitions(analysis_tests PRIVATE RHEOSWEEP_EXE="$<TARGET_FILE:rheosweep>")
add_dependencies(analysis_tests rheosweep)
gtest_discover_tests(analysis_tests DISCOVERY_TIMEOUT 60)
# Headless Chromium on a generated report (skips without chromium unless CI=true).
add_executable(report_browser_tests test_report_browser.cpp)
target_link_libraries(report_browser_tests PRIVATE rheo_core rheo_test_support SQLite::SQLite3
  GTest::gtest_main rheo_warnings)
gtest_discover_tests(report_browser_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
