#include "engine/profile/text_file.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>

#include "engine/error.h"

namespace bounce::profile {

void writeTextFile(const std::filesystem::path& path, std::string_view text,
                   std::string_view what) {
  auto fail = [&](const char* action) {
    throw Error(std::string("cannot ") + action + " " + std::string(what) + " '" +
                path.string() + "': " + std::strerror(errno));
  };
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) fail("create");
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) fail("write");
}

}  // namespace bounce::profile
