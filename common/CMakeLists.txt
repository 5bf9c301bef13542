# rheo_common: code shared by worker and orchestrator (job spec, protocol codec, observables,
# steady-state analysis) and the util/ primitives (atomic file write, PATH lookup, template
# substitution). Depends on nothing of ours.
add_library(rheo_common STATIC
  src/json_limits.cpp
  src/json_schema.cpp
  src/job_spec.cpp
  src/job_status.cpp
  src/protocol.cpp
  src/start_gate.cpp
  src/result_event.cpp
  src/result_check.cpp
  src/observables.cpp
  src/steady_state.cpp
  src/util/atomic_file.cpp
  src/util/search_path.cpp
  src/util/substitute.cpp
  src/util/json_splice.cpp
  src/util/encode.cpp
  src/util/processes.cpp
  src/util/utc_time.cpp
  src/util/heap.cpp
  src/steady_estimator.cpp
  src/disturbance.cpp
  src/run_analysis.cpp
  src/jamming.cpp
  src/series_derive.cpp
  src/series_codec.cpp
)
rheo_embed_text(rheo_common job_schema ${PROJECT_SOURCE_DIR}/schemas/job.schema.json)
target_include_directories(rheo_common PUBLIC include)
target_link_libraries(rheo_common PUBLIC nlohmann_json::nlohmann_json PRIVATE valijson rheo_warnings
                      PkgConfig::ZSTD)
set_target_properties(rheo_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
