// The wire walk: accepts exactly the well-formed messages of each type (so its layouts match
// lcm_types/*.lcm), and rejects every corrupt length before lcm-gen's decode could misuse it.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "endoservo/messaging/wire_check.hpp"
#include "messages_for_tests.hpp"

namespace endoservo::messaging {
namespace {

using namespace testing;

template <typename T>
void expectExactLayout(const T& m) {
  const auto buf = encoded(m);
  EXPECT_EQ(checkWire<T>(buf.data(), buf.size()), "") << WireLayoutOf<T>::get().type_name;
  // One byte less or more is not one message.
  EXPECT_NE(checkWire<T>(buf.data(), buf.size() - 1), "");
  auto longer = buf;
  longer.push_back(0);
  EXPECT_NE(checkWire<T>(longer.data(), longer.size()), "");
}

TEST(WireCheck, LayoutOfEveryTypeMatchesItsEncoding) {
  expectExactLayout(sampleFrame());
  expectExactLayout(sampleMasterCommand());
  expectExactLayout(sampleForce());
  expectExactLayout(sampleTipTrack());
  expectExactLayout(sampleTarget());
  expectExactLayout(sampleTrackerInit());
  expectExactLayout(sampleAxisCommand());
  expectExactLayout(sampleAxisState());
  expectExactLayout(sampleServoStatus());
  expectExactLayout(sampleForceFeedback());
  expectExactLayout(sampleTipTruth());
  expectExactLayout(sampleRoadmap());
}

TEST(WireCheck, AnotherTypesBytesAreRejectedByFingerprint) {
  const auto buf = encoded(sampleForce());
  const std::string why = checkWire<endoservo_lcm::master_command_t>(buf.data(), buf.size());
  EXPECT_NE(why.find("fingerprint"), std::string::npos) << why;
}

TEST(WireCheck, AnOlderVersionOfATypeIsRejectedNamingBothFingerprints) {
  // tip_track_t as it was before status_text: the same fields up to status, the old fingerprint.
  auto m = sampleTipTrack();
  m.status_text = "";
  std::vector<uint8_t> buf = encoded(m);
  buf.resize(buf.size() - 5);  // the empty string: a 4-byte length and its NUL
  const uint64_t old_hash = 0x69dcccf4add7df29ULL;
  for (int i = 0; i < 8; ++i) buf[static_cast<size_t>(i)] = static_cast<uint8_t>(old_hash >> (56 - 8 * i));
  const std::string why = checkWire<endoservo_lcm::tip_track_t>(buf.data(), buf.size());
  char now[19];
  std::snprintf(now, sizeof now, "0x%016llx",
                static_cast<unsigned long long>(endoservo_lcm::tip_track_t::getHash()));
  EXPECT_EQ(why, std::string("tip_track_t: fingerprint 0x69dcccf4add7df29 is not this build's ") + now +
                     " (another type, or another version of it: a log recorded before the type changed)");
}

void putInt32(std::vector<uint8_t>& b, size_t pos, int32_t v) {
  const auto u = static_cast<uint32_t>(v);
  b[pos] = static_cast<uint8_t>(u >> 24);
  b[pos + 1] = static_cast<uint8_t>(u >> 16);
  b[pos + 2] = static_cast<uint8_t>(u >> 8);
  b[pos + 3] = static_cast<uint8_t>(u);
}

// frame_t wire: hash 8, utime 8, sequence 8, source len at 24.
constexpr size_t kFrameSourceLenAt = 24;

TEST(WireCheck, NegativeOrHugeStringLengthIsRejected) {
  auto buf = encoded(sampleFrame());
  for (int32_t bad : {0, -1, -2, INT32_MIN, INT32_MAX, 1000}) {
    auto b = buf;
    putInt32(b, kFrameSourceLenAt, bad);
    const std::string why = checkWire<endoservo_lcm::frame_t>(b.data(), b.size());
    EXPECT_NE(why.find("string length"), std::string::npos) << bad << ": " << why;
  }
}

TEST(WireCheck, ArrayCountBeyondTheMessageIsRejected) {
  const auto frame = sampleFrame();
  auto buf = encoded(frame);
  // num_data_bytes sits just before the data: at the end minus data size minus 4.
  const size_t count_at = buf.size() - frame.data.size() - 4;
  for (int32_t bad : {-1, INT32_MIN, 19, INT32_MAX}) {
    auto b = buf;
    putInt32(b, count_at, bad);
    const std::string why = checkWire<endoservo_lcm::frame_t>(b.data(), b.size());
    EXPECT_NE(why, "") << bad;
  }
}

TEST(WireCheck, WhateverItAcceptsDecodesAndEverythingElseIsNamed) {
  // Random corruption of valid messages: checkWire must never accept something decode()
  // rejects; every rejection says why.
  std::mt19937 rng(1234);
  const std::vector<std::vector<uint8_t>> seeds = {
      encoded(sampleFrame()), encoded(sampleTarget()), encoded(sampleAxisState()),
      encoded(sampleServoStatus()), encoded(sampleTipTruth())};
  int accepted = 0, rejected = 0;
  for (int round = 0; round < 20000; ++round) {
    const auto& seed = seeds[static_cast<size_t>(round) % seeds.size()];
    auto b = seed;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int i = 0; i < flips; ++i) b[8 + rng() % (b.size() - 8)] = static_cast<uint8_t>(rng());
    if (rng() % 5 == 0) b.resize(8 + rng() % (b.size() - 8));
    const size_t which = static_cast<size_t>(round) % seeds.size();
    std::string why;
    int decoded = 0;
    switch (which) {
      case 0: { why = checkWire<endoservo_lcm::frame_t>(b.data(), b.size());
        endoservo_lcm::frame_t m; if (why.empty()) decoded = m.decode(b.data(), 0, static_cast<int>(b.size())); break; }
      case 1: { why = checkWire<endoservo_lcm::target_t>(b.data(), b.size());
        endoservo_lcm::target_t m; if (why.empty()) decoded = m.decode(b.data(), 0, static_cast<int>(b.size())); break; }
      case 2: { why = checkWire<endoservo_lcm::axis_state_t>(b.data(), b.size());
        endoservo_lcm::axis_state_t m; if (why.empty()) decoded = m.decode(b.data(), 0, static_cast<int>(b.size())); break; }
      case 3: { why = checkWire<endoservo_lcm::servo_status_t>(b.data(), b.size());
        endoservo_lcm::servo_status_t m; if (why.empty()) decoded = m.decode(b.data(), 0, static_cast<int>(b.size())); break; }
      default: { why = checkWire<endoservo_lcm::tip_truth_t>(b.data(), b.size());
        endoservo_lcm::tip_truth_t m; if (why.empty()) decoded = m.decode(b.data(), 0, static_cast<int>(b.size())); break; }
    }
    if (why.empty()) {
      ++accepted;
      ASSERT_EQ(decoded, static_cast<int>(b.size())) << "round " << round;
    } else {
      ++rejected;
    }
  }
  // Both outcomes occur, so the loop exercised the walk both ways.
  EXPECT_GT(accepted, 100);
  EXPECT_GT(rejected, 100);
}

}  // namespace
}  // namespace endoservo::messaging
