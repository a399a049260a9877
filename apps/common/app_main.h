#pragma once
// The apps' main(): parse the arguments, print the usage for --help, run; what is thrown
// becomes one line "<app>: error: <what>" on stderr and the apps' exit code.
#include <cstdio>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "engine/error.h"

namespace bounce::cli {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;         // a bake, a device, a file that failed
constexpr int kExitBadInput = 2;       // a bad option, or cli::BadInput from the run
constexpr int kExitInterrupted = 130;  // bake::Cancelled (Ctrl-C), as a shell reports SIGINT

// Bad input the run finds (a scene file that does not exist): exit code 2, as a bad option.
struct BadInput : Error {
  using Error::Error;
};

struct App {
  const char* name;                    // "bake": the prefix of error messages
  std::string usage;                   // printed for --help
  const char* interrupted = nullptr;   // the line for bake::Cancelled; nullptr: an error as others
};

// Prints "<app>: error: <what>" and returns `code`.
int fail(const App& app, const char* what, int code);
// run(), with what it throws turned into messages and exit codes.
int runGuarded(const App& app, const std::function<int()>& run);

// Options: default-constructible, with a `help` member that parse sets for --help.
template <class Options>
int appMain(const App& app, int argc, char** argv, Options (*parse)(const std::vector<std::string>&),
            int (*run)(const Options&)) {
  Options options;
  try {
    options = parse(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const std::exception& e) {
    return fail(app, e.what(), kExitBadInput);
  }
  if (options.help) {
    std::printf("%s", app.usage.c_str());
    return kExitOk;
  }
  return runGuarded(app, [&] { return run(options); });
}

}  // namespace bounce::cli
