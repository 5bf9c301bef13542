#pragma once
// Writing a file so that readers (and a restart after a crash or power loss) see either the old
// content or the whole new one, never a part.
#include <filesystem>
#include <string_view>

namespace rheo::util {

/// Writes TEXT to FILE atomically and durably: into "FILE.tmp" beside it, fsync, rename over
/// FILE, fsync of the directory. Throws std::system_error (errno's code; what() names the path
/// and the step that failed). A failed call leaves FILE as it was (and may leave FILE.tmp).
void write_file_atomically(const std::filesystem::path& file, std::string_view text);

/// Makes FILE hold TEXT, for a file derived from state kept elsewhere and re-derived on every
/// start (JOB.json from the database): nothing is written when FILE already holds exactly
/// TEXT; otherwise TEXT goes into "FILE.tmp" and is renamed over FILE, so readers see the old
/// or the new content, without fsync (after a power loss FILE may be old or empty, and the
/// next start finds it differs and writes it again). Returns whether it wrote. Throws
/// std::system_error like write_file_atomically.
bool update_derived_file(const std::filesystem::path& file, std::string_view text);

/// Makes FILE, written by someone else (LAMMPS's restart files), durable: fsync of FILE and of
/// its directory. Throws std::system_error naming the path.
void fsync_file(const std::filesystem::path& file);

}  // namespace rheo::util
