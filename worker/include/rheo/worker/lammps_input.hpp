#pragma once
// The LAMMPS commands of the protocol (docs/physics.md), as plain strings. The worker
// sends them through lammps_command(); the speed benchmark writes the very same commands into
// an input script for `lmp`, so the two run identical physics.
#include <filesystem>
#include <string>
#include <vector>

#include "rheo/job_spec.hpp"

namespace rheo::worker {

/// Compute and fix IDs the worker extracts.
inline constexpr const char* kStressFix = "rheo_stress";
inline constexpr const char* kStressFixPressure = "rheo_stress_press";  ///< fix nh's own compute
inline constexpr const char* kContactCompute = "rheo_contacts";
inline constexpr const char* kContactSumCompute = "rheo_contact_sum";
inline constexpr const char* kFabricCompute = "rheo_fabric";
inline constexpr const char* kKineticCompute = "rheo_ke";

/// Global settings that must precede read_data / read_restart.
std::vector<std::string> preamble_commands();

/// Fresh start: preamble, read_data DATA_FILE, then the interaction and the stress control.
std::vector<std::string> fresh_start_commands(const JobSpec& spec,
                                              const std::filesystem::path& data_file);

/// Resume: preamble, read_restart RESTART_FILE, then the same interaction and stress control as
/// a fresh start (LAMMPS restores fix nh's state when the fix is defined again with its ID).
std::vector<std::string> resume_commands(const JobSpec& spec,
                                         const std::filesystem::path& restart_file);

/// Pair style, neighbor settings, time step, fix nph/sphere with the full stress tensor, the
/// computes of the observables and thermo settings.
std::vector<std::string> protocol_commands(const JobSpec& spec);

/// A path quoted for a LAMMPS command line.
std::string lammps_quote(const std::filesystem::path& path);

}  // namespace rheo::worker
