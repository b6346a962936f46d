#pragma once
// The simulator library's one exception root. Config mistakes in a phantom or scenario file
// are core::ConfigError (file, key, line); SimError is for inputs that are wrong at run time
// (a NaN axis position, a route to a branch that does not exist, an empty image buffer).
#include <stdexcept>
#include <string>

#include "endoservo/core/error.hpp"

namespace endoservo::sim {

class SimError : public core::Error {
 public:
  using core::Error::Error;
};

}  // namespace endoservo::sim
