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

}  // namespace rheo::util
