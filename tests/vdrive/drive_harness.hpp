#pragma once
// A virtual drive on an in-process bus with a scripted peer ("tester") and a clock the test
// steps: every frame the drive sends is collected with the drive's time.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/nmt.hpp"
#include "endoservo/canopen/pdo.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"

namespace endoservo::vdrive::testing {

constexpr canopen::NodeId kNode = 5;
constexpr canopen::NodeId kTerminal = 127;

struct SentFrame {
  int64_t utime = 0;
  can::Frame frame;
};

class DriveHarness {
 public:
  explicit DriveHarness(DriveConfig config = defaultConfig())
      : tester_(bus_.connect("tester")), drive_end_(bus_.connect("drive")),
        drive_(*drive_end_, quiet(config)) {
    drive_.poll(now_);
    collect();
  }

  /// The drive logs every event at info level; the tests check events by state instead.
  static DriveConfig quiet(DriveConfig c) {
    spdlog::set_level(spdlog::level::warn);
    return c;
  }
  static DriveConfig defaultConfig() {
    DriveConfig c;
    c.node_id = kNode;
    return c;
  }

  VirtualDrive& drive() { return drive_; }
  can::InProcessBus& bus() { return bus_; }
  int64_t now() const { return now_; }

  /// Sends a frame from the tester and lets the drive handle it at the present time.
  void send(const can::Frame& f) {
    tester_->send(f, std::chrono::microseconds(0));
    drive_.poll(now_);
    collect();
  }
  /// Advances the clock by `ms` in steps of `step_us`, polling the drive at each step.
  void run(int64_t ms, int64_t step_us = 1000) {
    const int64_t end = now_ + ms * 1000;
    while (now_ < end) {
      now_ = std::min(end, now_ + step_us);
      drive_.poll(now_);
      collect();
    }
  }

  /// SDO upload; returns the decoded response (the drive answers within the same poll).
  canopen::SdoResponse sdoRead(uint16_t index, uint8_t sub) {
    const size_t before = frames_.size();
    send(canopen::encodeSdoUploadRequest(kNode, index, sub));
    return sdoResponseSince(before);
  }
  canopen::SdoResponse sdoWrite(uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
    const size_t before = frames_.size();
    send(canopen::encodeSdoDownloadRequest(kNode, index, sub, value, size));
    return sdoResponseSince(before);
  }
  /// Writes and fails the test on an abort.
  void sdoWriteOk(uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
    const auto r = sdoWrite(index, sub, value, size);
    ASSERT_EQ(r.kind, canopen::SdoResponse::Kind::kDownloadAck)
        << std::hex << index << ":" << int(sub) << " abort 0x" << r.abort_code << " "
        << canopen::sdoAbortName(r.abort_code);
  }

  void nmt(canopen::NmtCommand c, canopen::NodeId node = kNode) { send(canopen::encodeNmt(c, node)); }
  void rpdo(uint16_t controlword, int32_t velocity) {
    send(canopen::encodeRpdo1(kNode, {controlword, velocity}));
  }
  void terminalHeartbeat() {
    send(canopen::encodeHeartbeat(kTerminal, canopen::NmtState::kOperational));
  }
  /// Operational, profile velocity mode, enabled by RPDO (0x06, 0x07, 0x0F).
  void enable(uint32_t accel_inc_s2 = 10000, uint32_t quick_inc_s2 = 100000) {
    sdoWriteOk(0x6060, 0, 3, 1);
    sdoWriteOk(0x6083, 0, accel_inc_s2, 4);
    sdoWriteOk(0x6084, 0, accel_inc_s2, 4);
    sdoWriteOk(0x6085, 0, quick_inc_s2, 4);
    nmt(canopen::NmtCommand::kStart);
    rpdo(0x06, 0);
    rpdo(0x07, 0);
    rpdo(0x0F, 0);
    ASSERT_EQ(drive_.status().power_state, DriveState::kOperationEnabled);
  }

  const std::vector<SentFrame>& frames() const { return frames_; }
  void clearFrames() { frames_.clear(); }
  std::vector<SentFrame> framesWithId(uint32_t id) const {
    std::vector<SentFrame> out;
    for (const auto& f : frames_)
      if (f.frame.id == id) out.push_back(f);
    return out;
  }
  std::optional<SentFrame> lastWithId(uint32_t id) const {
    for (auto it = frames_.rbegin(); it != frames_.rend(); ++it)
      if (it->frame.id == id) return *it;
    return std::nullopt;
  }

 private:
  void collect() {
    while (auto f = tester_->receive(std::chrono::microseconds(0))) frames_.push_back({now_, *f});
  }
  canopen::SdoResponse sdoResponseSince(size_t before) {
    for (size_t i = before; i < frames_.size(); ++i)
      if (frames_[i].frame.id == canopen::cob::sdoResponse(kNode))
        return canopen::decodeSdoResponse(frames_[i].frame);
    ADD_FAILURE() << "no SDO response from the drive";
    return {};
  }

  can::InProcessBus bus_;
  std::unique_ptr<can::InProcessBus::Endpoint> tester_;
  std::unique_ptr<can::InProcessBus::Endpoint> drive_end_;
  int64_t now_ = 1'000'000;
  VirtualDrive drive_;
  std::vector<SentFrame> frames_;
};

}  // namespace endoservo::vdrive::testing
