# bench_series: bytes per sample of the stored series, import and read-back rates
# (docs/benchmarks.md, "Time series").
add_executable(bench_series bench_series.cpp)
target_include_directories(bench_series PRIVATE ${PROJECT_SOURCE_DIR}/orchestrator/store)
target_link_libraries(bench_series PRIVATE rheo_core SQLite::SQLite3 rheo_warnings)
