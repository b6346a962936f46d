#include "endoservo/can/error.hpp"

#include <cstring>

namespace endoservo::can {

std::string Error::describe(const std::string& interface_name, const std::string& what,
                            int errno_value) {
  std::string message = "can: ";
  if (!interface_name.empty()) message += interface_name + ": ";
  message += what;
  if (errno_value != 0) {
    message += ": ";
    message += std::strerror(errno_value);
    message += " (errno " + std::to_string(errno_value) + ")";
  }
  return message;
}

}  // namespace endoservo::can
