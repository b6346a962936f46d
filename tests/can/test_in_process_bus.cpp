// The in-memory bus: broadcast to every other endpoint (never back to the sender), filters,
// bounded queues with a drop count, bus-off latch, fault injection, threads.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "endoservo/can/in_process_bus.hpp"

namespace can = endoservo::can;
using namespace std::chrono_literals;

TEST(InProcessBus, EveryOtherEndpointReceivesNotTheSender) {
  can::InProcessBus bus("test");
  auto a = bus.connect("a");
  auto b = bus.connect("b");
  auto c = bus.connect("c");
  EXPECT_EQ(bus.endpointCount(), 3u);
  a->send(can::makeFrame(0x123, {1, 2, 3}), 1ms);
  for (auto* receiver : {b.get(), c.get()}) {
    const auto frame = receiver->receive(100ms);
    ASSERT_TRUE(frame.has_value()) << receiver->name();
    EXPECT_EQ(can::toString(*frame), "123#010203");
    EXPECT_GT(frame->timestamp_utime, 0);
  }
  EXPECT_FALSE(a->receive(0us).has_value());
  EXPECT_EQ(a->name(), "test/a");
  EXPECT_EQ(bus.framesCarried(), 1u);
}

TEST(InProcessBus, KeepsOrderAndTimesOut) {
  can::InProcessBus bus;
  auto a = bus.connect("a");
  auto b = bus.connect("b");
  for (uint8_t i = 0; i < 10; ++i) a->send(can::makeFrame(0x200, {i}), 1ms);
  for (uint8_t i = 0; i < 10; ++i) {
    const auto frame = b->receive(100ms);
    ASSERT_TRUE(frame.has_value());
    EXPECT_EQ(frame->data[0], i);
  }
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(b->receive(20ms).has_value());
  EXPECT_GE(std::chrono::steady_clock::now() - start, 20ms);  // it did wait, not return early
}

TEST(InProcessBus, AppliesEachEndpointsFilters) {
  can::InProcessBus bus;
  auto sender = bus.connect("sender");
  auto heartbeats = bus.connect("heartbeats", can::parseFilterList("700:780,#0"));
  auto everything = bus.connect("everything");
  sender->send(can::makeFrame(0x181, {}), 1ms);
  sender->send(can::makeFrame(0x705, {0x05}), 1ms);
  can::Frame bus_off;
  bus_off.error = true;
  bus_off.id = 0x40;
  bus_off.dlc = 8;
  bus.inject(bus_off);
  const auto first = heartbeats->receive(100ms);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->id, 0x705u);
  EXPECT_FALSE(heartbeats->receive(0us).has_value());  // neither 0x181 nor the error frame
  int count = 0;
  while (everything->receive(0us)) ++count;
  EXPECT_EQ(count, 3);
}

TEST(InProcessBus, CountsWhatAFullQueueDrops) {
  can::InProcessBus bus;
  auto sender = bus.connect("sender");
  auto slow = bus.connect("slow", {}, 4);
  for (int i = 0; i < 10; ++i) sender->send(can::makeFrame(0x100, {}), 1ms);
  EXPECT_EQ(slow->droppedFrameCount(), 6u);
  int count = 0;
  while (slow->receive(0us)) ++count;
  EXPECT_EQ(count, 4);
}

TEST(InProcessBus, BusOffLatchesUntilReset) {
  can::InProcessBus bus;
  auto node = bus.connect("node");
  can::Frame bus_off;
  bus_off.error = true;
  bus_off.id = 0x40;  // CAN_ERR_BUSOFF
  bus_off.dlc = 8;
  bus.inject(bus_off);
  EXPECT_FALSE(node->busOffLatched());  // not seen yet: latched when received
  const auto frame = node->receive(100ms);
  ASSERT_TRUE(frame.has_value());
  EXPECT_TRUE(frame->error);
  EXPECT_TRUE(node->busOffLatched());
  try {
    node->send(can::makeFrame(0x080, {}), 1ms);
    ADD_FAILURE() << "sent while bus-off";
  } catch (const can::BusOffError& e) {
    EXPECT_EQ(e.interfaceName(), "inproc/node");
  }
  EXPECT_TRUE(node->busOffLatched());  // still latched: only an explicit reset clears it
  node->resetBusOff();
  EXPECT_NO_THROW(node->send(can::makeFrame(0x080, {}), 1ms));
}

TEST(InProcessBus, DropRuleLosesChosenFrames) {
  can::InProcessBus bus;
  auto drive = bus.connect("drive");
  auto master = bus.connect("master");
  bus.setDropRule([](const can::Frame& f) { return f.id == 0x705; });  // heartbeat of node 5
  drive->send(can::makeFrame(0x705, {0x05}), 1ms);
  drive->send(can::makeFrame(0x185, {0x01}), 1ms);
  const auto frame = master->receive(100ms);
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->id, 0x185u);
  EXPECT_FALSE(master->receive(0us).has_value());
  bus.setDropRule(nullptr);
  drive->send(can::makeFrame(0x705, {0x05}), 1ms);
  EXPECT_TRUE(master->receive(100ms).has_value());
}

TEST(InProcessBus, RejectsInvalidFramesAndOutlivesTheBus) {
  std::unique_ptr<can::InProcessBus::Endpoint> orphan;
  {
    can::InProcessBus bus;
    orphan = bus.connect("orphan");
    can::Frame invalid;
    invalid.id = 0x800;  // does not fit 11 bits
    EXPECT_THROW(orphan->send(invalid, 1ms), can::FrameFormatError);
    EXPECT_THROW(bus.inject(invalid), can::FrameFormatError);
  }
  EXPECT_NO_THROW(orphan->send(can::makeFrame(0x1, {}), 1ms));
  EXPECT_FALSE(orphan->receive(1ms).has_value());
}

TEST(InProcessBus, CarriesFramesBetweenThreads) {
  can::InProcessBus bus;
  auto producer = bus.connect("producer");
  auto consumer = bus.connect("consumer");
  constexpr int kFrames = 5000;
  std::thread sender([&] {
    for (int i = 0; i < kFrames; ++i) {
      producer->send(can::makeFrame(0x181, {static_cast<uint8_t>(i & 0xFF),
                                            static_cast<uint8_t>(i >> 8)}),
                     1ms);
    }
  });
  int received = 0;
  bool in_order = true;
  while (received < kFrames) {
    const auto frame = consumer->receive(2s);
    if (!frame) break;
    const int value = frame->data[0] | (frame->data[1] << 8);
    in_order = in_order && value == received;
    ++received;
  }
  sender.join();
  EXPECT_EQ(received, kFrames);
  EXPECT_TRUE(in_order);
  EXPECT_EQ(consumer->droppedFrameCount(), 0u);
}
