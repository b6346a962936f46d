// The real endoservo-master on real kernel interfaces (inside the qemu guest): two /dev/uinput
// devices play the master's motion sensor (a mouse) and its foot switch; the master finds them
// by name through evdev, grabs them, and publishes master_command_t on LCM (UDP multicast),
// which this test records. Scale and sign, dead-man, e-stop, mode keys, unplug and replug,
// the exclusive grab, calibration.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <libevdev/libevdev.h>
#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "endoservo/master/console.hpp"
#include "hardware_support.hpp"

using namespace endoservo;
using namespace endoservo::hardware;
using namespace std::chrono_literals;
using M = endoservo_lcm::master_command_t;

namespace {

constexpr const char* kMasterExe = ENDOSERVO_MASTER_EXE;
/// Bounds of waits: they stop a hung scenario, they do not measure speed (TCG is slow).
// Sanitized binaries in the emulated guest run several times slower: the waits scale with them.
constexpr auto kLimit = 20s * ENDOSERVO_TEST_WAIT_SCALE;

master::ConsoleConfig consoleConfig() {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("master.yaml"));
  return master::ConsoleConfig::fromConfig(doc.section("master"));
}

/// The displacement the published velocities add up to over master commands [from, to).
struct Travel {
  double push_mm = 0, rotation_deg = 0;
};
Travel integrate(const std::vector<M>& ms, size_t from, size_t to) {
  Travel t;
  for (size_t i = std::max<size_t>(from, 1); i < to && i < ms.size(); ++i) {
    const double dt = (ms[i].utime - ms[i - 1].utime) * 1e-6;
    t.push_mm += ms[i].push_pull_velocity_mm_s * dt;
    t.rotation_deg += ms[i].rotation_velocity_deg_s * dt;
  }
  return t;
}

bool lastIs(const Recorded& r, const std::function<bool(const M&)>& p) { return !r.master.empty() && p(r.master.back()); }

}  // namespace

TEST(UinputMaster, ReadsTheSensorAndTheFootSwitchThroughEvdev) {
  const auto cfg = consoleConfig();
  auto sensor = std::make_unique<UinputDevice>(cfg.sensor.value, UinputDevice::Kind::kMouse);
  auto pedal = std::make_unique<UinputDevice>(cfg.switches.value, UinputDevice::Kind::kFootSwitch);
  LcmRecorder lcm;
  const std::string dir = logDir();
  ChildProcess master({kMasterExe}, dir + "/master.log");
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.status == M::STATUS_OK; }); }, kLimit))
      << "no OK master command" << tailOf(master);

  // Grabbed: nobody else (the desktop) gets the sensor's events.
  {
    const int fd = ::open(sensor->devnode().c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(fd, 0);
    ::libevdev* dev = nullptr;
    ASSERT_EQ(libevdev_new_from_fd(fd, &dev), 0);
    EXPECT_EQ(libevdev_grab(dev, LIBEVDEV_GRAB), -EBUSY) << "the master did not grab " << sensor->devnode();
    libevdev_free(dev);
    ::close(fd);
  }

  // No dead-man, no motion.
  for (int i = 0; i < 20; ++i) {
    sensor->move(0, 1);
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(100ms);
  lcm.with([](const Recorded& r) {
    for (const M& m : r.master) {
      EXPECT_FALSE(m.deadman_pressed);
      EXPECT_EQ(m.push_pull_velocity_mm_s, 0.0);
    }
  });

  // Mode key: a tap asks for teleop for a while.
  pedal->tap(KEY_T);
  EXPECT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.mode_request == M::MODE_TELEOP; }); }, kLimit));
  pedal->tap(KEY_A);
  EXPECT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.mode_request == M::MODE_ARM; }); }, kLimit));

  // Dead-man held, then a known motion: 200 counts along and 100 around.
  pedal->key(KEY_B, true);
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.deadman_pressed; }); }, kLimit))
      << tailOf(master);
  const size_t start = lcm.with([](const Recorded& r) { return r.master.size(); });
  for (int i = 0; i < 200; ++i) {
    sensor->move(i % 2, 1);
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(400ms);  // the filter's tail (20 ms time constant) dies out
  const size_t forward_end = lcm.with([](const Recorded& r) { return r.master.size(); });
  for (int i = 0; i < 100; ++i) {
    sensor->move(0, -1);
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(400ms);
  const size_t back_end = lcm.with([](const Recorded& r) { return r.master.size(); });
  lcm.with([&](const Recorded& r) {
    const Travel fwd = integrate(r.master, start, forward_end);
    const Travel back = integrate(r.master, forward_end, back_end);
    const double push_mm = 200 / cfg.push_pull_counts_per_mm;
    const double rot_deg = master::surfaceMmToDeg(100 / cfg.rotation_counts_per_mm, cfg.catheter_diameter_mm);
    std::printf("travel from the published velocities: push %.3f mm (counts say %.3f), rotation %.1f deg (%.1f), back %.3f mm (%.3f)\n",
                fwd.push_mm, push_mm, fwd.rotation_deg, rot_deg, back.push_mm, -100 / cfg.push_pull_counts_per_mm);
    EXPECT_NEAR(fwd.push_mm, push_mm, 0.1 * push_mm);
    EXPECT_NEAR(fwd.rotation_deg, rot_deg, 0.1 * rot_deg);
    EXPECT_NEAR(back.push_mm, -100 / cfg.push_pull_counts_per_mm, 0.1 * 100 / cfg.push_pull_counts_per_mm);
    EXPECT_NEAR(back.rotation_deg, 0.0, 0.01);  // the filter tail of the first motion
  });

  // E-stop is a level.
  pedal->key(KEY_ESC, true);
  EXPECT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.estop_pressed; }); }, kLimit));
  pedal->key(KEY_ESC, false);
  EXPECT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return !m.estop_pressed; }); }, kLimit));

  // Unplug the sensor with the dead-man held: released, with a status saying why.
  sensor.reset();
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.status == M::STATUS_SENSOR_UNPLUGGED; }); }, kLimit))
      << tailOf(master);
  lcm.with([](const Recorded& r) {
    EXPECT_FALSE(r.master.back().deadman_pressed);
    EXPECT_EQ(r.master.back().push_pull_velocity_mm_s, 0.0);
    EXPECT_NE(r.master.back().status_text.find("unplugged"), std::string::npos) << r.master.back().status_text;
  });
  // Plugged back: found again (within reopen_interval_ms); the pedal, held all along, counts
  // only after a release.
  sensor = std::make_unique<UinputDevice>(cfg.sensor.value, UinputDevice::Kind::kMouse);
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.status == M::STATUS_OK; }); }, kLimit))
      << tailOf(master);
  EXPECT_FALSE(lcm.with([](const Recorded& r) { return r.master.back().deadman_pressed; }))
      << "a pedal held through the unplug must be released first";
  pedal->key(KEY_B, false);
  pedal->key(KEY_B, true);
  EXPECT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.deadman_pressed; }); }, kLimit));

  // Unplug the foot switch: released; plugged back with the pedal up, then pressed.
  pedal.reset();
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.status == M::STATUS_SWITCH_UNPLUGGED; }); }, kLimit))
      << tailOf(master);
  EXPECT_FALSE(lcm.with([](const Recorded& r) { return r.master.back().deadman_pressed; }));
  pedal = std::make_unique<UinputDevice>(cfg.switches.value, UinputDevice::Kind::kFootSwitch);
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.status == M::STATUS_OK; }); }, kLimit));
  pedal->key(KEY_B, true);
  EXPECT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.deadman_pressed; }); }, kLimit));

  // Rate: commands are numbered without gaps (figure printed, not asserted: TCG).
  lcm.with([](const Recorded& r) {
    const double span_s = (r.master.back().utime - r.master.front().utime) * 1e-6;
    std::printf("master_command_t: %zu received over %.1f s = %.0f Hz in the guest; sequence %lld..%lld\n",
                r.master.size(), span_s, (r.master.size() - 1) / span_s,
                static_cast<long long>(r.master.front().sequence), static_cast<long long>(r.master.back().sequence));
  });
  EXPECT_EQ(master.stop(SIGTERM, 5000ms), 0) << tailOf(master);
  EXPECT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return !m.deadman_pressed && m.status != M::STATUS_OK; }); }, kLimit))
      << "a stopping master says the dead-man is released";
}

TEST(UinputMaster, CalibrationCountsAKnownLength) {
  const auto cfg = consoleConfig();
  UinputDevice sensor(cfg.sensor.value, UinputDevice::Kind::kMouse);
  UinputDevice pedal(cfg.switches.value, UinputDevice::Kind::kFootSwitch);
  LcmRecorder lcm;
  const std::string dir = logDir();
  ChildProcess master({kMasterExe, "--calibrate", "push_pull", "--length-mm", "10"}, dir + "/calibrate.log");
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.status == M::STATUS_CALIBRATING; }); }, kLimit))
      << tailOf(master);
  pedal.key(KEY_B, true);
  std::this_thread::sleep_for(200ms);  // a few publish periods: the press is seen
  for (int i = 0; i < 126; ++i) {      // 10 mm at 12.6 counts/mm, in steps of 3 counts
    sensor.move(0, 3);
    std::this_thread::sleep_for(2ms);
  }
  std::this_thread::sleep_for(200ms);
  pedal.key(KEY_B, false);
  const auto rc = master.wait(10000ms);
  ASSERT_TRUE(rc.has_value()) << tailOf(master);
  EXPECT_EQ(*rc, 0) << tailOf(master);
  lcm.with([](const Recorded& r) {
    for (const M& m : r.master) EXPECT_FALSE(m.deadman_pressed) << "calibration never commands";
  });
  std::ifstream log(master.logPath());
  std::stringstream text;
  text << log.rdbuf();
  EXPECT_NE(text.str().find("378 counts over 10 mm = 37.8 counts/mm"), std::string::npos) << text.str();
}

TEST(UinputMaster, AMissingDeviceIsAStatusNotAnExit) {
  LcmRecorder lcm;
  const std::string dir = logDir();
  ChildProcess master({kMasterExe, "--set", "master.sensor.value=no such sensor"}, dir + "/missing.log");
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, [](const M& m) { return m.status == M::STATUS_SENSOR_UNPLUGGED; }); }, kLimit))
      << tailOf(master);
  lcm.with([](const Recorded& r) {
    EXPECT_NE(r.master.back().status_text.find("no such sensor"), std::string::npos) << r.master.back().status_text;
  });
  EXPECT_TRUE(master.running());
  EXPECT_EQ(master.stop(SIGTERM, 5000ms), 0);
}
