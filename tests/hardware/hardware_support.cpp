#include "hardware_support.hpp"

#include <libevdev/libevdev-uinput.h>
#include <libevdev/libevdev.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "endoservo/messaging/config.hpp"

namespace endoservo::hardware {

UinputDevice::UinputDevice(const std::string& name, Kind kind) {
  dev_ = libevdev_new();
  libevdev_set_name(dev_, name.c_str());
  libevdev_set_id_bustype(dev_, BUS_USB);
  if (kind == Kind::kMouse) {
    libevdev_enable_event_type(dev_, EV_REL);
    libevdev_enable_event_code(dev_, EV_REL, REL_X, nullptr);
    libevdev_enable_event_code(dev_, EV_REL, REL_Y, nullptr);
    libevdev_enable_event_type(dev_, EV_KEY);
    libevdev_enable_event_code(dev_, EV_KEY, BTN_LEFT, nullptr);
    libevdev_enable_event_code(dev_, EV_KEY, BTN_RIGHT, nullptr);
  } else {
    libevdev_enable_event_type(dev_, EV_KEY);
    for (int code : {KEY_B, KEY_ESC, KEY_A, KEY_T, KEY_U, KEY_H, KEY_R})
      libevdev_enable_event_code(dev_, EV_KEY, static_cast<unsigned>(code), nullptr);
  }
  const int rc = libevdev_uinput_create_from_device(dev_, LIBEVDEV_UINPUT_OPEN_MANAGED, &uidev_);
  if (rc < 0) {
    libevdev_free(dev_);
    throw std::runtime_error("cannot create uinput device '" + name + "' through /dev/uinput: " +
                             std::strerror(-rc) + " (needs the uinput module and root)");
  }
}

UinputDevice::~UinputDevice() {
  if (uidev_) libevdev_uinput_destroy(uidev_);
  if (dev_) libevdev_free(dev_);
}

void UinputDevice::move(int dx, int dy) {
  if (dx) libevdev_uinput_write_event(uidev_, EV_REL, REL_X, dx);
  if (dy) libevdev_uinput_write_event(uidev_, EV_REL, REL_Y, dy);
  libevdev_uinput_write_event(uidev_, EV_SYN, SYN_REPORT, 0);
}

void UinputDevice::key(int code, bool down) {
  libevdev_uinput_write_event(uidev_, EV_KEY, static_cast<unsigned>(code), down ? 1 : 0);
  libevdev_uinput_write_event(uidev_, EV_SYN, SYN_REPORT, 0);
}

void UinputDevice::tap(int code) {
  key(code, true);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  key(code, false);
}

std::string UinputDevice::devnode() const {
  const char* n = libevdev_uinput_get_devnode(uidev_);
  return n ? n : "";
}

namespace {
std::string defaultUrl() {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("messaging.yaml"));
  return messaging::MessagingConfig::fromConfig(doc.section("messaging")).lcm_url;
}
}  // namespace

LcmRecorder::LcmRecorder() : bus_(defaultUrl()) {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("messaging.yaml"));
  const auto ch = messaging::MessagingConfig::fromConfig(doc.section("messaging")).channels;
  auto add = [this](auto& vec) {
    return [this, &vec](const auto& m, const messaging::ReceiveInfo&) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        vec.push_back(m);
      }
      changed_.notify_all();
    };
  };
  bus_.subscribe<endoservo_lcm::master_command_t>(ch.master_command, add(rec_.master));
  bus_.subscribe<endoservo_lcm::force_reading_t>(ch.force_reading, add(rec_.force));
  bus_.subscribe<endoservo_lcm::servo_status_t>(ch.servo_status, add(rec_.status));
  bus_.subscribe<endoservo_lcm::axis_state_t>(ch.axis_state, add(rec_.axis_state));
  bus_.subscribe<endoservo_lcm::axis_command_t>(ch.axis_command, add(rec_.axis_command));
  bus_.subscribe<endoservo_lcm::force_feedback_t>(ch.force_feedback, add(rec_.feedback));
  thread_ = std::thread([this] {
    while (!stop_) bus_.handle(50);
  });
}

LcmRecorder::~LcmRecorder() {
  stop_ = true;
  thread_.join();
}

bool LcmRecorder::waitUntil(const std::function<bool(const Recorded&)>& pred, std::chrono::milliseconds limit) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, limit, [&] { return pred(rec_); });
}

std::string logDir() {
  const char* t = std::getenv("TMPDIR");
  std::string dir = std::string(t && *t ? t : "/tmp") + "/endoservo-hardware-XXXXXX";
  if (!::mkdtemp(dir.data())) throw std::runtime_error("mkdtemp " + dir + ": " + std::strerror(errno));
  return dir;
}

std::string tailOf(const ChildProcess& p) { return "\n--- " + p.name() + " (" + p.logPath() + "):\n" + p.logTail(40); }

}  // namespace endoservo::hardware
