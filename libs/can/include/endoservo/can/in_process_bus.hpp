#pragma once
// A CAN bus in memory, for fast unit tests of the CANopen master against virtual drives in one
// process. Like a real bus it is a broadcast medium: every endpoint receives the frames the
// other endpoints send, never its own. Thread-safe: endpoints may live in different threads.
//
//   can::InProcessBus bus;
//   auto master = bus.connect("master");
//   auto drive = bus.connect("drive-1");
//   master->send(can::makeFrame(0x000, {0x01, 0x00}), 1ms);   // drive->receive(...) gets it
//
// Fault injection for tests: inject() puts a frame on the bus as if from a node outside (an
// error frame, garbage), setDropRule() makes the medium lose chosen frames.
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "endoservo/can/bus.hpp"
#include "endoservo/can/filter.hpp"

namespace endoservo::can {

/// Frames an endpoint can hold unread before new ones are dropped (and counted in
/// droppedFrameCount()), like a socket's receive buffer: a few seconds of a busy 1 Mbit/s bus.
constexpr std::size_t kInProcessQueueCapacity = 16384;

class InProcessBus {
 public:
  class Endpoint;

  /// `name` appears in error messages of its endpoints ("inproc/master").
  explicit InProcessBus(std::string name = "inproc");
  ~InProcessBus();
  InProcessBus(const InProcessBus&) = delete;
  InProcessBus& operator=(const InProcessBus&) = delete;

  /// A new node on the bus. It may outlive this object (it then hears nobody).
  std::unique_ptr<Endpoint> connect(const std::string& endpoint_name, FilterSet filters = {},
                                    std::size_t queue_capacity = kInProcessQueueCapacity);

  /// Delivers `frame` to every endpoint (subject to their filters), as if another node sent
  /// it; an error frame announcing bus-off latches bus-off in every endpoint that receives it.
  void inject(const Frame& frame);
  /// Frames for which `rule` returns true are lost by the medium (nobody receives them). Used
  /// to simulate a drive whose heartbeat stops reaching the master. Pass nullptr to clear.
  /// The rule runs with the medium locked: it must not use this bus or its endpoints.
  void setDropRule(std::function<bool(const Frame&)> rule);

  /// Frames carried so far (sent or injected and not dropped by the rule).
  uint64_t framesCarried() const;
  std::size_t endpointCount() const;

 private:
  struct Medium;
  struct Queue;
  std::shared_ptr<Medium> medium_;
};

class InProcessBus::Endpoint : public Bus {
 public:
  ~Endpoint() override;
  /// Never blocks (the medium has no arbitration or transmit queue), so `timeout` is unused.
  /// Throws BusOffError while bus-off is latched, FrameFormatError for an invalid frame.
  void send(const Frame& frame, std::chrono::microseconds timeout) override;
  std::optional<Frame> receive(std::chrono::microseconds timeout) override;
  std::string name() const override;
  bool busOffLatched() const override;
  void resetBusOff() override;
  uint64_t droppedFrameCount() const override;

 private:
  friend class InProcessBus;
  Endpoint(std::shared_ptr<Medium> medium, std::shared_ptr<Queue> queue);
  std::shared_ptr<Medium> medium_;
  std::shared_ptr<Queue> queue_;
};

}  // namespace endoservo::can
