// The one exception type of nrmf: a message a user can act on (the CLI prints "nrmf: error: <what>").
#pragma once

#include <stdexcept>
#include <string>

namespace nrmf {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace nrmf
