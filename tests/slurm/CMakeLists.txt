# tests for the Slurm executor: settings parsing (no Slurm needed) and a real one-node Slurm
# started by scripts/slurm-up.sh (as root). Without root and without a running Slurm the Slurm
# tests skip, unless CI=true or RHEO_REQUIRE_SLURM=1, where they fail.
add_executable(slurm_tests test_slurm_settings.cpp test_slurm_executor.cpp)
target_link_libraries(slurm_tests PRIVATE rheo_core GTest::gtest_main rheo_warnings)
target_compile_definitions(slurm_tests PRIVATE
  RHEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RHEO_TEST_WORKER="${CMAKE_CURRENT_SOURCE_DIR}/protocol-worker.sh")
# One Slurm for all: the tests start/stop it and must not overlap.
gtest_discover_tests(slurm_tests DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK slurm TIMEOUT 180)
