#include "apps/common/args.h"

#include "engine/error.h"

namespace bounce::cli {

bool Args::next() {
  if (next_ >= args_.size()) return false;
  flag_ = next_++;
  return true;
}

const std::string& Args::value() {
  if (next_ >= args_.size()) throw Error(flag() + ": missing value");
  return args_[next_++];
}

void parseFlags(const std::vector<std::string>& args, const std::function<bool(Args&)>& take) {
  Args a(args);
  while (a.next())
    if (!take(a)) a.unknown();
}

void Args::unknown() const { throw Error("unknown option " + flag() + " (see --help)"); }

}  // namespace bounce::cli
