# rheosweep-fake-worker: the test double of rheosweep-worker (speaks the real protocol).
add_executable(rheosweep-fake-worker fake_worker.cpp)
target_link_libraries(rheosweep-fake-worker PRIVATE rheo_common rheo_warnings)
