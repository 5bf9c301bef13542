# Worker tests: pure logic (fast) and end-to-end runs of the real rheosweep-worker with LAMMPS.
# The worker's internal units (worker/src/*.hpp) are tested beside the public ones.
add_executable(worker_unit_tests
  test_particle_packing.cpp
  test_series_and_samples.cpp
  test_checkpoint_store.cpp
  test_exit_report.cpp
  test_result_builder.cpp)
target_link_libraries(worker_unit_tests PRIVATE rheo_worker_lib GTest::gtest_main rheo_warnings)
target_include_directories(worker_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/worker/src)
gtest_discover_tests(worker_unit_tests DISCOVERY_TIMEOUT 60)

# The LAMMPS session on a small real serial LAMMPS, in this process: apart from the unit tests,
# because LAMMPS itself leaks at exit and the sanitized run (which builds worker_unit_tests)
# leaves every LAMMPS test out.
add_executable(worker_lammps_session_tests test_lammps_session.cpp)
target_link_libraries(worker_lammps_session_tests PRIVATE rheo_worker_lib GTest::gtest_main
                                                          rheo_warnings)
target_include_directories(worker_lammps_session_tests PRIVATE ${PROJECT_SOURCE_DIR}/worker/src)
gtest_discover_tests(worker_lammps_session_tests DISCOVERY_TIMEOUT 60)

find_program(RHEO_MPIRUN NAMES mpirun mpiexec)
add_executable(worker_e2e_tests test_worker_e2e.cpp)
target_link_libraries(worker_e2e_tests PRIVATE rheo_worker_lib GTest::gtest_main rheo_warnings)
target_compile_definitions(worker_e2e_tests PRIVATE
  RHEO_WORKER_EXE="$<TARGET_FILE:rheosweep-worker>"
  RHEO_MPIRUN="${RHEO_MPIRUN}"
  RHEO_EVENT_SCHEMA="${PROJECT_SOURCE_DIR}/schemas/worker-event.schema.json")
add_dependencies(worker_e2e_tests rheosweep-worker)
gtest_discover_tests(worker_e2e_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Checkpoints and resumes are invisible to the trajectory (issue 16): real LAMMPS, two pressures.
add_executable(checkpoint_invisible_tests test_checkpoint_invisible.cpp)
target_link_libraries(checkpoint_invisible_tests PRIVATE rheo_worker_lib GTest::gtest_main rheo_warnings)
target_compile_definitions(checkpoint_invisible_tests PRIVATE
  RHEO_WORKER_EXE="$<TARGET_FILE:rheosweep-worker>"
  RHEO_EVENT_SCHEMA="${PROJECT_SOURCE_DIR}/schemas/worker-event.schema.json")
add_dependencies(checkpoint_invisible_tests rheosweep-worker)
gtest_discover_tests(checkpoint_invisible_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
