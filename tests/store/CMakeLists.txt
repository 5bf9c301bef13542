# store_tests: the SQLite Store on temporary database files (fast; no processes).
add_executable(store_tests test_store.cpp)
target_link_libraries(store_tests PRIVATE rheo_core SQLite::SQLite3 GTest::gtest_main rheo_warnings)
target_compile_definitions(store_tests PRIVATE RHEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(store_tests DISCOVERY_TIMEOUT 60)
