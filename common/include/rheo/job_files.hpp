#pragma once
// The names of the files in a job directory, for both sides: the orchestrator writes JOB.json
// and worker.stderr and reads what the worker writes (docs/worker-protocol.md, "Files in the job
// directory").
namespace rheo {

inline constexpr const char* kJobFile = "JOB.json";        ///< the job specification
inline constexpr const char* kResultFile = "result.json";  ///< the worker's result event
inline constexpr const char* kRejectedResultFile = "result.json.rejected";  ///< set aside
inline constexpr const char* kSeriesFile = "series.csv";  ///< the time series (default name)
inline constexpr const char* kWorkerStderrFile = "worker.stderr";
inline constexpr const char* kProtocolGarbageFile = "protocol-garbage.log";  ///< non-event lines
inline constexpr const char* kCheckpointStateFile = "checkpoint.json";
/// The generation before checkpoint.json, kept (with its restart file) so that --resume can fall
/// back to it when the newest checkpoint is unusable.
inline constexpr const char* kPreviousCheckpointStateFile = "checkpoint.prev.json";
inline constexpr const char* kLammpsLogFile = "log.lammps";
inline constexpr const char* kInitialDataFile = "initial.data";

}  // namespace rheo
