#include "endoservo/master/evdev_device.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <libevdev/libevdev.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

#include "endoservo/master/error.hpp"

namespace endoservo::master {

DeviceError::DeviceError(std::string path, int error_number, const std::string& what)
    : MasterError(path + ": " + what + (error_number ? std::string(": ") + std::strerror(error_number) : "")),
      path_(std::move(path)),
      errno_(error_number) {}

namespace {

struct Probe {
  std::string name, phys;
};

bool probe(const std::string& path, Probe* p) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return false;
  struct libevdev* dev = nullptr;
  const bool ok = libevdev_new_from_fd(fd, &dev) == 0;
  if (ok) {
    p->name = libevdev_get_name(dev) ? libevdev_get_name(dev) : "";
    p->phys = libevdev_get_phys(dev) ? libevdev_get_phys(dev) : "";
    libevdev_free(dev);
  }
  ::close(fd);
  return ok;
}

std::vector<std::string> eventNodes() {
  std::vector<std::string> nodes;
  if (DIR* d = ::opendir("/dev/input")) {
    while (const dirent* e = ::readdir(d))
      if (std::strncmp(e->d_name, "event", 5) == 0) nodes.push_back(std::string("/dev/input/") + e->d_name);
    ::closedir(d);
  }
  // event2 before event10: the lowest number is the oldest device.
  std::sort(nodes.begin(), nodes.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  return nodes;
}

}  // namespace

std::string findInputDevice(const DeviceSelector& s, std::string* why) {
  if (s.by == DeviceSelector::By::kPath) {
    char resolved[PATH_MAX];
    if (::realpath(s.value.c_str(), resolved) == nullptr) {
      *why = s.describe() + " not found (" + std::strerror(errno) + ")";
      return {};
    }
    return resolved;
  }
  const std::vector<std::string> nodes = eventNodes();
  int unreadable = 0;
  for (const std::string& node : nodes) {
    Probe p;
    if (!probe(node, &p)) {
      ++unreadable;
      continue;
    }
    if ((s.by == DeviceSelector::By::kName && p.name == s.value) ||
        (s.by == DeviceSelector::By::kPhys && p.phys == s.value))
      return node;
  }
  *why = s.describe() + " not found among " + std::to_string(nodes.size()) + " input device(s)";
  if (unreadable > 0)
    *why += " (" + std::to_string(unreadable) + " not readable: run as root or in group 'input')";
  return {};
}

EvdevDevice::EvdevDevice(DeviceSelector selector) : selector_(std::move(selector)) {}

EvdevDevice::~EvdevDevice() { close(); }

void EvdevDevice::close() {
  if (dev_) libevdev_free(dev_);
  dev_ = nullptr;
  if (fd_ >= 0) ::close(fd_);  // closing releases the grab
  fd_ = -1;
}

std::string EvdevDevice::open() {
  close();
  std::string why;
  const std::string path = findInputDevice(selector_, &why);
  if (path.empty()) return why;
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return DeviceError(path, errno, "cannot open " + selector_.describe()).what();
  struct libevdev* dev = nullptr;
  if (const int rc = libevdev_new_from_fd(fd, &dev); rc < 0) {
    ::close(fd);
    return DeviceError(path, -rc, "not an evdev device").what();
  }
  if (selector_.grab) {
    if (const int rc = libevdev_grab(dev, LIBEVDEV_GRAB); rc < 0) {
      libevdev_free(dev);
      ::close(fd);
      return DeviceError(path, -rc, "cannot grab " + selector_.describe() +
                                        (rc == -EBUSY ? " (another process holds it)" : ""))
          .what();
    }
  }
  fd_ = fd;
  dev_ = dev;
  path_ = path;
  name_ = libevdev_get_name(dev) ? libevdev_get_name(dev) : "";
  return {};
}

bool EvdevDevice::keyDown(int code) const {
  return dev_ && code >= 0 && libevdev_get_event_value(dev_, EV_KEY, static_cast<unsigned>(code)) != 0;
}

std::string EvdevDevice::read(std::vector<InputEvent>& out) {
  if (!dev_) return "not open";
  unsigned flags = LIBEVDEV_READ_FLAG_NORMAL;
  for (;;) {
    input_event ev{};
    const int rc = libevdev_next_event(dev_, flags, &ev);
    if (rc == LIBEVDEV_READ_STATUS_SUCCESS || rc == LIBEVDEV_READ_STATUS_SYNC) {
      if (rc == LIBEVDEV_READ_STATUS_SYNC && flags == LIBEVDEV_READ_FLAG_NORMAL) {
        // SYN_DROPPED: the kernel's buffer overran; replay the state the device has now.
        ++dropped_syncs_;
        flags = LIBEVDEV_READ_FLAG_SYNC;
        continue;
      }
      if (ev.type == EV_REL || ev.type == EV_KEY)
        out.push_back({ev.type, ev.code, ev.value});
      continue;
    }
    if (rc == -EAGAIN) {
      if (flags == LIBEVDEV_READ_FLAG_SYNC) {  // resync done; back to normal events
        flags = LIBEVDEV_READ_FLAG_NORMAL;
        continue;
      }
      return {};
    }
    const std::string why = rc == -ENODEV ? selector_.describe() + " (" + path_ + ") unplugged"
                                          : DeviceError(path_, -rc, "read failed").what();
    close();
    return why;
  }
}

}  // namespace endoservo::master
