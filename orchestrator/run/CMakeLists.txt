# run: `rheosweep run` around the scheduler: run_campaign.cpp puts the parts together
# (signals, progress line, store sink, recovery of a crashed run, backend choice, MPI launcher,
# writer lock, worker lookup). The headers here are private to this folder.
target_sources(rheo_core PRIVATE
  backend.cpp
  find_worker.cpp
  ingest_result.cpp
  job_text.cpp
  leftover_workers.cpp
  mpi_launcher.cpp
  progress_line.cpp
  recorded_series.cpp
  recovery.cpp
  run_campaign.cpp
  run_controls.cpp
  signal_guard.cpp
  store_sink.cpp
  writer_lock.cpp
)
# A rheosweep run from the build tree finds the worker built beside it (installed copies find
# their sibling in bin/ first).
set_source_files_properties(find_worker.cpp TARGET_DIRECTORY rheo_core PROPERTIES
  COMPILE_DEFINITIONS "RHEO_BUILD_TREE_WORKER=\"$<TARGET_FILE:rheosweep-worker>\"")
