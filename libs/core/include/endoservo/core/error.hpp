#pragma once
// The one root of every endoservo exception. Each library derives its own root from it
// (core::ConfigError, can::Error, canopen::Error, tracking::TrackingError, ...), so an app's
// last-resort handler can tell the project's errors (named, with the value or errno involved)
// from a bug's std::logic_error or an allocation failure.
#include <stdexcept>

namespace endoservo::core {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace endoservo::core
