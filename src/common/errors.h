// The one base of every "the user's input is at fault" error (a missing file, a bad field, an absurd
// flag): front ends map it to their own answer (exit 2, HTTP 400) without knowing each module's type.
#pragma once

#include <stdexcept>

namespace travsim {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace travsim
