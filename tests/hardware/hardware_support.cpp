#include "hardware_support.hpp"

#include <libevdev/libevdev-uinput.h>
#include <libevdev/libevdev.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <cstring>
#include <stdexcept>

#include "endoservo/can/filter.hpp"
#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/io_profiles.hpp"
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

void setFifo(std::thread& t, int priority, const char* who) {
  sched_param param{};
  param.sched_priority = priority;
  if (const int err = pthread_setschedparam(t.native_handle(), SCHED_FIFO, &param))
    throw std::runtime_error(std::string(who) + ": SCHED_FIFO " + std::to_string(priority) + " refused: " + std::strerror(err));
}

LcmRecorder::LcmRecorder(int realtime_priority) : bus_(defaultUrl()) {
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
  // Every message counts (the tests integrate velocities over them): queues of seconds'
  // worth, not LCM's 30, for a recorder the emulated CPU runs late.
  constexpr int kQueueCapacity = 10000;
  for (const messaging::Bus::SubscriptionId id :
       {bus_.subscribe<endoservo_lcm::master_command_t>(ch.master_command, add(rec_.master)),
        bus_.subscribe<endoservo_lcm::force_reading_t>(ch.force_reading, add(rec_.force)),
        bus_.subscribe<endoservo_lcm::servo_status_t>(ch.servo_status, add(rec_.status)),
        bus_.subscribe<endoservo_lcm::axis_state_t>(ch.axis_state, add(rec_.axis_state)),
        bus_.subscribe<endoservo_lcm::axis_command_t>(ch.axis_command, add(rec_.axis_command)),
        bus_.subscribe<endoservo_lcm::force_feedback_t>(ch.force_feedback, add(rec_.feedback))})
    bus_.setQueueCapacity(id, kQueueCapacity);
  thread_ = std::thread([this] {
    while (!stop_) bus_.handle(50);
  });
  if (realtime_priority > 0) {
    try {
      setFifo(thread_, realtime_priority, "LCM recorder");
    } catch (...) {
      stop_ = true;
      thread_.join();
      throw;
    }
  }
}

LcmRecorder::~LcmRecorder() {
  stop_ = true;
  thread_.join();
}

bool LcmRecorder::waitUntil(const std::function<bool(const Recorded&)>& pred, std::chrono::milliseconds limit) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, limit, [&] { return pred(rec_); });
}

void raiseSocketReceiveBuffers(int bytes) {
  for (const char* file : {"/proc/sys/net/core/rmem_max", "/proc/sys/net/core/rmem_default"}) {
    std::FILE* f = std::fopen(file, "w");
    if (!f || std::fprintf(f, "%d\n", bytes) < 0 || std::fclose(f) != 0)
      throw std::runtime_error(std::string("cannot write ") + file + ": " + std::strerror(errno) + " (needs root, as in the guest)");
  }
}

int raiseSoftirqThreads(int priority) {
  int raised = 0;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = entry.path().filename();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream comm(entry.path() / "comm");
    std::string name;
    if (!std::getline(comm, name) || name.rfind("ksoftirqd/", 0) != 0) continue;
    sched_param param{};
    param.sched_priority = priority;
    if (::sched_setscheduler(std::stoi(pid), SCHED_FIFO, &param) != 0)
      throw std::runtime_error("SCHED_FIFO " + std::to_string(priority) + " for " + name + " (pid " + pid +
                               ") refused: " + std::strerror(errno));
    ++raised;
  }
  if (raised == 0) throw std::runtime_error("no ksoftirqd thread found in /proc");
  return raised;
}

std::vector<std::string> withSets(std::vector<std::string> argv, const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) argv.insert(argv.end(), {"--set", o});
  return argv;
}

namespace {
can::SocketCanOptions sdoAnswersOf(canopen::NodeId node, const std::string& interface) {
  can::SocketCanOptions o;
  o.interface_name = interface;
  char filters[32];  // the node's SDO answers, and error frames
  std::snprintf(filters, sizeof filters, "%03X:7FF,#0", static_cast<unsigned>(canopen::cob::sdoResponse(node)));
  o.filters = can::parseFilterList(filters);
  return o;
}
}  // namespace

IoModuleProbe::IoModuleProbe(canopen::NodeId node, const std::string& interface)
    : node_(node), bus_(sdoAnswersOf(node, interface)), sdo_(bus_, core::steadyClock(), std::chrono::milliseconds(1000)) {}

std::optional<int16_t> IoModuleProbe::analogueOutput(int channel) {
  try {
    return static_cast<int16_t>(sdo_.upload(node_, canopen::cia401::kAnalogueOutput16, static_cast<uint8_t>(channel)));
  } catch (const canopen::Error&) {
    return std::nullopt;
  }
}

bool IoModuleProbe::outputBecomes(int16_t expected, std::chrono::milliseconds limit, int16_t* last, int channel) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (const auto v = analogueOutput(channel)) {
      *last = *v;
      if (*v == expected) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::string logDir() {
  // ENDOSERVO_HARDWARE_LOG_DIR: a folder that outlives the guest (one shared with it, e.g. under
  // the build tree), to read the logs after a run.
  const char* keep = std::getenv("ENDOSERVO_HARDWARE_LOG_DIR");
  const char* t = std::getenv("TMPDIR");
  std::string dir = std::string(keep && *keep ? keep : t && *t ? t : "/tmp") + "/endoservo-hardware-XXXXXX";
  if (!::mkdtemp(dir.data())) throw std::runtime_error("mkdtemp " + dir + ": " + std::strerror(errno));
  return dir;
}

void writeRecorded(const Recorded& r, const std::string& dir) {
  auto open = [&](const char* name, const char* header) {
    std::FILE* f = std::fopen((dir + "/" + name).c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + dir + "/" + name + ": " + std::strerror(errno));
    std::fputs(header, f);
    return f;
  };
  std::FILE* f = open("master.csv", "utime,sequence,push_mm_s,rotation_deg_s,deadman,mode_request,status\n");
  for (const auto& m : r.master)
    std::fprintf(f, "%lld,%lld,%.6f,%.6f,%d,%d,%d\n", static_cast<long long>(m.utime), static_cast<long long>(m.sequence),
                 m.push_pull_velocity_mm_s, m.rotation_velocity_deg_s, m.deadman_pressed, m.mode_request, m.status);
  std::fclose(f);
  f = open("axis_command.csv", "utime,sequence,push_mm_s,rotation_deg_s,source\n");
  for (const auto& c : r.axis_command)
    std::fprintf(f, "%lld,%lld,%.6f,%.6f,%d\n", static_cast<long long>(c.utime), static_cast<long long>(c.sequence),
                 c.push_pull_velocity_mm_s, c.rotation_velocity_deg_s, c.source);
  std::fclose(f);
  f = open("axis_state.csv", "utime,push_mm,push_mm_s,rotation_deg,rotation_deg_s\n");
  for (const auto& a : r.axis_state)
    std::fprintf(f, "%lld,%.6f,%.6f,%.6f,%.6f\n", static_cast<long long>(a.utime), a.push_pull_position_mm,
                 a.push_pull_velocity_mm_s, a.rotation_position_deg, a.rotation_velocity_deg_s);
  std::fclose(f);
  f = open("servo_status.csv", "utime,state,previous_state,transition_utime,reason_code,reason\n");
  for (const auto& s : r.status)
    std::fprintf(f, "%lld,%d,%d,%lld,%d,\"%s\"\n", static_cast<long long>(s.utime), s.state, s.previous_state,
                 static_cast<long long>(s.transition_utime), s.reason_code, s.reason.c_str());
  std::fclose(f);
}

std::string tailOf(const ChildProcess& p) { return "\n--- " + p.name() + " (" + p.logPath() + "):\n" + p.logTail(40); }

}  // namespace endoservo::hardware
