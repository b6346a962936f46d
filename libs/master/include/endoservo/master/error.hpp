#pragma once
// The master console library's errors: one root, master::MasterError.
#include <stdexcept>
#include <string>

namespace endoservo::master {

/// Root of the master library's errors.
class MasterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An input device could not be opened, grabbed or read; carries the path and errno.
class DeviceError : public MasterError {
 public:
  DeviceError(std::string path, int error_number, const std::string& what);
  const std::string& path() const { return path_; }
  int errorNumber() const { return errno_; }

 private:
  std::string path_;
  int errno_;
};

}  // namespace endoservo::master
