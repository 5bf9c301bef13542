# bench_store: status() / views / import rate on a paper-sized database (docs/database.md).
add_executable(bench_store bench_store.cpp)
target_link_libraries(bench_store PRIVATE rheo_core rheo_warnings)
