#pragma once
// The apps' parse loop (parseFlags) and its cursor over the arguments (Args), flag by flag,
// that takes a flag's value and says what is wrong in the words every app uses:
//
//   cli::parseFlags(args, [&](cli::Args& a) {
//     if (a.isHelp()) o.help = true;
//     else if (a.is("--out")) o.out = a.value();
//     else if (a.is("--spp")) o.spp = a.number<uint32_t>(1, 1000000);
//     else return false;  // unknown
//     return true;
//   });
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "apps/common/cli.h"

namespace bounce::cli {

class Args {
 public:
  explicit Args(const std::vector<std::string>& args) : args_(args) {}

  // Moves to the next flag (the first on the first call); false after the last argument.
  bool next();
  const std::string& flag() const { return args_[flag_]; }
  bool is(std::string_view name) const { return flag() == name; }
  bool isHelp() const { return is("--help") || is("-h"); }

  // The argument after the flag (taken), or bounce::Error "<flag>: missing value".
  const std::string& value();
  // The value through parse(flag, text), e.g. cli::dropBudget.
  template <class Parse>
  auto value(Parse parse) {
    const std::string& text = value();
    return parse(flag(), text);
  }
  // The value as a number in lo..hi (cli::number).
  template <class T>
  T number(T lo, T hi) {
    const std::string& text = value();
    return cli::number<T>(flag(), text, lo, hi);
  }
  // The value as a comma-separated list, each part through parse(flag, part).
  template <class Parse>
  auto list(Parse parse) {
    std::vector<decltype(parse(flag(), std::string()))> out;
    for (const std::string& part : split(value())) out.push_back(parse(flag(), part));
    return out;
  }

  // Throws bounce::Error "unknown option <flag> (see --help)".
  [[noreturn]] void unknown() const;

 private:
  const std::vector<std::string>& args_;
  size_t flag_ = 0, next_ = 0;
};

// Every flag of args, in order, to take(a), which takes the flag's value and returns true, or
// returns false for a flag it does not know: bounce::Error "unknown option <flag> (see --help)".
void parseFlags(const std::vector<std::string>& args, const std::function<bool(Args&)>& take);

}  // namespace bounce::cli
