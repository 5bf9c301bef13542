# store_tests: the SQLite Store on temporary database files (fast; no processes).
add_executable(store_tests test_store.cpp test_analysis_reads.cpp test_sqlite.cpp)
target_link_libraries(store_tests PRIVATE rheo_core rheo_test_support SQLite::SQLite3 GTest::gtest_main
                                          rheo_warnings)
target_compile_definitions(store_tests PRIVATE RHEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(store_tests DISCOVERY_TIMEOUT 60)

# The samples table seen by other SQLite clients: sqlite3 with .load, Python's sqlite3 module.
add_executable(series_client_tests test_series_clients.cpp)
target_link_libraries(series_client_tests PRIVATE rheo_core SQLite::SQLite3 GTest::gtest_main
                                                  rheo_warnings)
target_compile_definitions(series_client_tests PRIVATE
  RHEO_SERIES_EXTENSION="$<TARGET_FILE:rheosweep_series>"
  RHEO_SERIES_PYTHON_DIR="${PROJECT_BINARY_DIR}/lib")
add_dependencies(series_client_tests rheosweep_series)
gtest_discover_tests(series_client_tests DISCOVERY_TIMEOUT 60)
