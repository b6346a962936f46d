#pragma once
// The harness's exception root: what of the simulated world could not be set up or went
// wrong while it ran (a drive thread that ended, a route the phantom does not have, ...).
#include <stdexcept>
#include <string>

namespace endoservo::harness {

class HarnessError : public std::runtime_error {
 public:
  explicit HarnessError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace endoservo::harness
