#pragma once
// The one exception type for errors a user can cause: bad files, bad parameters, missing
// device features. The message names the input and the problem; callers print it and exit
// non-zero (apps) or fail (tests). Internal invariants use assert instead.
#include <stdexcept>
#include <string>

namespace bounce {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace bounce
