#pragma once
// Errors of the messaging library. Every message names the channel or URL concerned and the
// offending value.
#include <stdexcept>
#include <string>

#include "endoservo/core/error.hpp"

namespace endoservo::messaging {

/// Root of the messaging library's errors.
class MessagingError : public core::Error {
 public:
  using core::Error::Error;
};

/// LCM could not be set up (bad URL, no multicast route, socket error) or its handle() failed.
class BusError : public MessagingError {
 public:
  BusError(const std::string& url, const std::string& message)
      : MessagingError("LCM '" + url + "': " + message), url_(url) {}
  const std::string& url() const { return url_; }

 private:
  std::string url_;
};

/// A message we were asked to publish (or a frame to decode) is not valid: NaN, sizes that do
/// not match, unknown enumeration value. Says which field and value.
class InvalidMessage : public MessagingError {
 public:
  using MessagingError::MessagingError;
};

}  // namespace endoservo::messaging
