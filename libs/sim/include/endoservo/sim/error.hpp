#pragma once
// The simulator library's one exception root. Config mistakes in a phantom or scenario file
// are core::ConfigError (file, key, line); SimError is for inputs that are wrong at run time
// (a NaN axis position, a route to a branch that does not exist, an empty image buffer).
#include <stdexcept>
#include <string>

namespace endoservo::sim {

class SimError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace endoservo::sim
