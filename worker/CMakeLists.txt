# rheosweep-worker: one simulation through the LAMMPS library (owned by the worker work).
find_package(MPI REQUIRED COMPONENTS CXX)

add_library(rheo_worker_lib STATIC
  src/particle_packing.cpp
  src/sample.cpp
  src/series_file.cpp
  src/lammps_input.cpp
  src/run_monitor.cpp
  src/half_step_velocities.cpp
  src/exit_report.cpp
  src/lammps_session.cpp
  src/checkpoint_store.cpp
  src/run_loop.cpp
  src/run_checkpoint.cpp
  src/result_builder.cpp
  src/worker.cpp
)
target_include_directories(rheo_worker_lib PUBLIC include)
target_link_libraries(rheo_worker_lib
  PUBLIC rheo_common nlohmann_json::nlohmann_json
  PRIVATE LAMMPS::lammps MPI::MPI_CXX rheo_warnings)

add_executable(rheosweep-worker src/main.cpp)
target_link_libraries(rheosweep-worker PRIVATE rheo_worker_lib CLI11::CLI11 MPI::MPI_CXX rheo_warnings)
install(TARGETS rheosweep-worker RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

