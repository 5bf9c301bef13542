# rheo_test_support: the helpers more than one test executable uses (header-only): a temporary
# directory (temp_dir.hpp), whole-file reads and writes (file_text.hpp), and the harness that
# runs the real `rheosweep` with the fake worker (cli_harness.hpp), and a synthetic sweep
# database of known rheology (synthetic_db.hpp; needs rheo_core and SQLite, which its users
# link). Included as "support/NAME.hpp".
add_library(rheo_test_support INTERFACE)
target_include_directories(rheo_test_support INTERFACE ${PROJECT_SOURCE_DIR}/tests)

add_executable(support_tests test_support.cpp)
target_link_libraries(support_tests PRIVATE rheo_test_support GTest::gtest_main rheo_warnings)
gtest_discover_tests(support_tests DISCOVERY_TIMEOUT 60)
