#pragma once
#include <filesystem>
#include <string_view>

namespace bounce::profile {

// Writes text to path, replacing it. Throws bounce::Error naming `what` and the path, with
// the system's reason, when the file cannot be created or written.
void writeTextFile(const std::filesystem::path& path, std::string_view text,
                   std::string_view what);

}  // namespace bounce::profile
