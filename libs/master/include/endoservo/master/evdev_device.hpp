#pragma once
// A Linux input device (evdev, /dev/input/event*) read through libevdev: found by name, phys
// or path (config DeviceSelector), grabbed exclusively (EVIOCGRAB) so the desktop does not see
// it, read without blocking (the caller polls fd()), and closed when it goes away (ENODEV on
// unplug) so that the caller can open() it again when it comes back.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "endoservo/master/console.hpp"

struct libevdev;  // libevdev's handle (global namespace)

namespace endoservo::master {

struct InputEvent {
  uint16_t type = 0;  ///< EV_REL, EV_KEY, ...
  uint16_t code = 0;
  int32_t value = 0;
};

/// The /dev/input/event* node the selector names, or "" with `why` (no such device, ...).
/// kPath follows symlinks (/dev/input/by-id/...); kName and kPhys scan /dev/input.
std::string findInputDevice(const DeviceSelector& selector, std::string* why);

class EvdevDevice {
 public:
  explicit EvdevDevice(DeviceSelector selector);
  ~EvdevDevice();
  EvdevDevice(const EvdevDevice&) = delete;
  EvdevDevice& operator=(const EvdevDevice&) = delete;

  /// Looks for the device, opens and (if configured) grabs it. "" on success, otherwise why
  /// not (not found, permission denied, grabbed by another process), naming the device.
  std::string open();
  void close();
  bool isOpen() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }
  const std::string& name() const { return name_; }
  const DeviceSelector& selector() const { return selector_; }
  /// The key's present state as the kernel reports it (after open: the state at open).
  bool keyDown(int code) const;

  /// Appends every pending event to `out`. Returns "" while the device is there; when it went
  /// away (unplugged) or failed, closes it and returns why. Events lost to a kernel buffer
  /// overrun (SYN_DROPPED) are resynchronised: key states are replayed, counts are lost (and
  /// counted in droppedSyncs()).
  std::string read(std::vector<InputEvent>& out);
  uint64_t droppedSyncs() const { return dropped_syncs_; }

 private:
  DeviceSelector selector_;
  int fd_ = -1;
  ::libevdev* dev_ = nullptr;
  std::string path_;
  std::string name_;
  uint64_t dropped_syncs_ = 0;
};

}  // namespace endoservo::master
