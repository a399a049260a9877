#include "apps/common/cli.h"

namespace bounce::cli {

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    out.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

std::pair<std::string, std::string> splitPair(const std::string& flag, const std::string& text, char separator,
                                              const std::string& form) {
  const size_t at = text.find(separator);
  if (at == std::string::npos) throw Error(flag + " " + text + ": expected " + form);
  return {text.substr(0, at), text.substr(at + 1)};
}

Size imageSize(const std::string& flag, const std::string& text, uint32_t lo) {
  constexpr uint32_t kMaxSide = 16384;
  const auto [width, height] = splitPair(flag, text, 'x', "WxH, e.g. 1280x720");
  return {number<uint32_t>(flag, width, lo, kMaxSide), number<uint32_t>(flag, height, lo, kMaxSide)};
}

}  // namespace bounce::cli
