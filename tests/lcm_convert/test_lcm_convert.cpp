// Every enumerator of every domain enum that crosses the wire maps to its own code and back;
// every wire code the validator accepts converts, every code it rejects does not; messages
// round trip; the reasons the operator used to be told wrongly are now their own.
#include <gtest/gtest.h>

#include <functional>
#include <set>
#include <string>
#include <vector>

#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/messaging/validate.hpp"
#include "messages_for_tests.hpp"

namespace endoservo::lcm_convert {
namespace {

namespace mt = messaging::testing;
using Status = endoservo_lcm::servo_status_t;
using supervisor::ModeRequest;
using supervisor::Reason;
using supervisor::State;

/// Every enumerator of E: the values 0, 1, ... that toLcm maps (it throws past the last one,
/// so a new enumerator without a mapping shows up as a smaller count than expected).
template <typename E>
std::vector<E> enumerators() {
  std::vector<E> all;
  for (int i = 0; i < 256; ++i) {
    try {
      (void)toLcm(static_cast<E>(i));
      all.push_back(static_cast<E>(i));
    } catch (const ConversionError&) {
      break;
    }
  }
  return all;
}

/// Every enumerator of E (there must be `count`) has a code of its own that `from` maps back.
template <typename E, typename From>
void expectEveryEnumeratorRoundTrips(size_t count, From from, const char* (*name)(E)) {
  const auto all = enumerators<E>();
  EXPECT_EQ(all.size(), count);
  std::set<int8_t> codes;
  for (E e : all) {
    const int8_t code = toLcm(e);
    EXPECT_TRUE(codes.insert(code).second) << name(e) << " shares code " << int{code};
    EXPECT_EQ(from(code), e) << name(e);
  }
}

/// For every int8 code: accepted by the validator (field set in a valid sample) <=> converts.
void expectValidatorAgrees(const std::function<std::string(int8_t)>& problem,
                           const std::function<void(int8_t)>& convert, const char* what) {
  for (int c = -128; c <= 127; ++c) {
    const auto code = static_cast<int8_t>(c);
    bool converts = true;
    try {
      convert(code);
    } catch (const ConversionError& e) {
      converts = false;
      EXPECT_EQ(e.value(), c);
    }
    EXPECT_EQ(problem(code).empty(), converts) << what << " code " << c << ": " << problem(code);
  }
}

TEST(LcmConvert, EveryStateRoundTrips) {
  expectEveryEnumeratorRoundTrips<State>(7, stateFromLcm, supervisor::toString);
  expectValidatorAgrees(
      [](int8_t c) { auto m = mt::sampleServoStatus(); m.state = c; return messaging::problemWith(m); },
      [](int8_t c) { (void)stateFromLcm(c); }, "state");
}

TEST(LcmConvert, EveryReasonHasItsOwnCodeAndRoundTrips) {
  // nullopt (SHUTDOWN, the old OPERATOR_REQUEST) compares unequal to every reason.
  expectEveryEnumeratorRoundTrips<Reason>(
      29, [](int8_t c) { return reasonFromLcm(c); }, supervisor::toString);
  // The process's own code and the old generic request code name no supervisor reason.
  EXPECT_FALSE(reasonFromLcm(Status::REASON_SHUTDOWN).has_value());
  EXPECT_FALSE(reasonFromLcm(Status::REASON_OPERATOR_REQUEST).has_value());
  expectValidatorAgrees(
      [](int8_t c) { auto m = mt::sampleServoStatus(); m.reason_code = c; return messaging::problemWith(m); },
      [](int8_t c) { (void)reasonFromLcm(c); }, "reason_code");
}

TEST(LcmConvert, EveryLinkGradeHasItsOwnCodeAndRoundTrips) {
  expectEveryEnumeratorRoundTrips<supervisor::LinkGrade>(4, linkGradeFromLcm, supervisor::toString);
  EXPECT_EQ(toLcm(Reason::kLinkLatency), Status::REASON_LINK_LATENCY);
  expectValidatorAgrees(
      [](int8_t c) { auto m = mt::sampleServoStatus(); m.link_status = c; return messaging::problemWith(m); },
      [](int8_t c) { (void)linkGradeFromLcm(c); }, "link_status");
}

TEST(LcmConvert, TheOperatorIsToldTheTrueReason) {
  // These three went out as master stale, dead-man released and operator request.
  EXPECT_EQ(toLcm(Reason::kBadInput), Status::REASON_BAD_INPUT);
  EXPECT_EQ(toLcm(Reason::kDeadManHeld), Status::REASON_DEADMAN_HELD);
  EXPECT_EQ(toLcm(Reason::kNoTarget), Status::REASON_NO_TARGET);
  // And these two were merged with a neighbour.
  EXPECT_EQ(toLcm(Reason::kForceStale), Status::REASON_FORCE_STALE);
  EXPECT_EQ(toLcm(Reason::kDrivesNotReady), Status::REASON_DRIVES_NOT_READY);
  // A route the servo gave up is not "no target".
  EXPECT_EQ(toLcm(Reason::kServoGaveUp), Status::REASON_SERVO_GAVE_UP);
}

TEST(LcmConvert, EveryGuidanceReasonRoundTrips) {
  using F = endoservo_lcm::force_feedback_t;
  expectEveryEnumeratorRoundTrips<servo::GuidanceReason>(5, guidanceReasonFromLcm, servo::toString);
  EXPECT_EQ(toLcm(servo::GuidanceReason::kOff), F::GUIDANCE_OFF);
  EXPECT_EQ(toLcm(servo::GuidanceReason::kAneurysmNeck), F::GUIDANCE_ANEURYSM_NECK);
  expectValidatorAgrees(
      [](int8_t c) { auto m = mt::sampleForceFeedback(); m.guidance = c; return messaging::problemWith(m); },
      [](int8_t c) { (void)guidanceReasonFromLcm(c); }, "guidance");
}

TEST(LcmConvert, ForceFeedbackSaysWhyTheLevelIsUp) {
  using F = endoservo_lcm::force_feedback_t;
  auto m = mt::sampleForceFeedback();
  m.guidance_level = 0.7;
  m.resistance_level = 0.7;
  m.status = F::STATUS_GUIDANCE;
  m.guidance = F::GUIDANCE_NONE;
  EXPECT_NE(messaging::problemWith(m).find("without a guidance reason"), std::string::npos) << messaging::problemWith(m);
  m.guidance = F::GUIDANCE_WRONG_BRANCH;
  EXPECT_EQ(messaging::problemWith(m), "");
  m.guidance_level = 1.2;
  EXPECT_NE(messaging::problemWith(m).find("guidance_level"), std::string::npos);
}

TEST(LcmConvert, EveryModeRequestRoundTrips) {
  expectEveryEnumeratorRoundTrips<ModeRequest>(7, modeRequestFromLcm, supervisor::toString);
  EXPECT_EQ(toLcm(ModeRequest::kNone), endoservo_lcm::master_command_t::MODE_NO_CHANGE);
  EXPECT_EQ(toLcm(ModeRequest::kTeleop), endoservo_lcm::master_command_t::MODE_TELEOP);
  expectValidatorAgrees(
      [](int8_t c) { auto m = mt::sampleMasterCommand(); m.mode_request = c; return messaging::problemWith(m); },
      [](int8_t c) { (void)modeRequestFromLcm(c); }, "mode_request");
}

TEST(LcmConvert, EveryTrackStatusRoundTripsAndReachesTheSupervisor) {
  expectEveryEnumeratorRoundTrips<tracking::TrackStatus>(
      3, [](int8_t c) { return trackStatusFromLcm(c); }, tracking::toString);
  std::set<supervisor::TrackQuality> qualities{trackQuality(std::nullopt)};
  for (tracking::TrackStatus s : enumerators<tracking::TrackStatus>()) {
    EXPECT_NE(toLcm(s), endoservo_lcm::tip_track_t::STATUS_NOT_INITIALISED);
    EXPECT_TRUE(qualities.insert(trackQuality(s)).second) << tracking::toString(s);
  }
  EXPECT_EQ(trackQuality(tracking::TrackStatus::kTracking), supervisor::TrackQuality::kTracking);
  EXPECT_EQ(trackQuality(tracking::TrackStatus::kLost), supervisor::TrackQuality::kLost);
  EXPECT_EQ(trackQuality(std::nullopt), supervisor::TrackQuality::kNone);
  EXPECT_FALSE(trackStatusFromLcm(endoservo_lcm::tip_track_t::STATUS_NOT_INITIALISED).has_value());
  expectValidatorAgrees(
      [](int8_t c) { auto m = mt::sampleTipTrack(); m.status = c; return messaging::problemWith(m); },
      [](int8_t c) { (void)trackStatusFromLcm(c); }, "tip_track_t.status");
}

TEST(LcmConvert, EveryAxisStatusRoundTrips) {
  expectEveryEnumeratorRoundTrips<axes::AxisStatus>(5, axisStatusFromLcm, axes::toString);
  expectValidatorAgrees(
      [](int8_t c) { auto m = mt::sampleAxisState(); m.push_pull_status = c; return messaging::problemWith(m); },
      [](int8_t c) { (void)axisStatusFromLcm(c); }, "push_pull_status");
}

TEST(LcmConvert, TipTrackRoundTrips) {
  tracking::TrackResult r;
  r.box = tracking::Box{120.5, 80.25, 14.0, 9.5};
  r.scale = 1.25;
  r.similarity = 0.8;
  r.iterations = 7;
  r.status = tracking::TrackStatus::kLowConfidence;
  const auto m = toTipTrack(r, 11, 22, 33);
  EXPECT_EQ(messaging::problemWith(m), "");
  EXPECT_EQ(m.frame_utime, 22);
  EXPECT_EQ(m.frame_sequence, 33);
  EXPECT_DOUBLE_EQ(m.box_left_px, 113.5);
  EXPECT_DOUBLE_EQ(m.box_top_px, 75.5);
  const auto back = trackResultFromLcm(m);
  ASSERT_TRUE(back.has_value());
  EXPECT_DOUBLE_EQ(back->box.cx, r.box.cx);
  EXPECT_DOUBLE_EQ(back->box.cy, r.box.cy);
  EXPECT_DOUBLE_EQ(back->box.width, r.box.width);
  EXPECT_DOUBLE_EQ(back->box.height, r.box.height);
  EXPECT_DOUBLE_EQ(back->scale, r.scale);
  EXPECT_DOUBLE_EQ(back->similarity, r.similarity);
  EXPECT_EQ(back->iterations, r.iterations);
  EXPECT_EQ(back->status, r.status);
  // A similarity a rounding hair above 1 still makes a valid message.
  r.similarity = 1.0 + 1e-12;
  EXPECT_EQ(messaging::problemWith(toTipTrack(r, 1, 2, 3)), "");
  const auto none = notInitialisedTipTrack(1, 2, 3);
  EXPECT_EQ(messaging::problemWith(none), "");
  EXPECT_FALSE(trackResultFromLcm(none).has_value());
}

/// `m` through its LCM encoding and back.
endoservo_lcm::tip_track_t throughTheWire(const endoservo_lcm::tip_track_t& m) {
  std::vector<uint8_t> bytes(static_cast<size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
  endoservo_lcm::tip_track_t back;
  EXPECT_EQ(back.decode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
  return back;
}

TEST(LcmConvert, TipTrackCarriesTheTrackersStatusText) {
  tracking::TrackResult r;
  r.box = tracking::Box{60.0, 40.0, 16.0, 16.0};
  r.status = tracking::TrackStatus::kLost;
  r.status_text = "lost: the candidate was refused, off the planned route";
  const auto m = toTipTrack(r, 1, 2, 3);
  EXPECT_EQ(m.status_text, r.status_text);
  EXPECT_EQ(messaging::problemWith(m), "");
  EXPECT_EQ(throughTheWire(m).status_text, r.status_text);
  // Rewriting a message in place replaces the text, shorter or longer.
  auto reused = m;
  r.status_text = "re-found after a loss";
  writeTipTrack(r, 4, 5, 6, reused);
  EXPECT_EQ(reused.status_text, "re-found after a loss");
  EXPECT_EQ(reused.frame_sequence, 6);
  r.status_text = "";
  writeTipTrack(r, 4, 5, 6, reused);
  EXPECT_EQ(reused.status_text, "");
  EXPECT_EQ(notInitialisedTipTrack(1, 2, 3).status_text, "");
}

TEST(LcmConvert, ATooLongStatusTextIsShortenedToTheMaximumEndingInAnEllipsis) {
  constexpr size_t kMax = endoservo_lcm::tip_track_t::MAX_STATUS_TEXT_BYTES;
  const std::string exact(kMax, 'a');
  std::string out;
  writeStatusText(exact.c_str(), out);
  EXPECT_EQ(out, exact) << "a text of the maximum length is kept whole";
  const std::string longer = std::string(kMax, 'b') + "tail";
  writeStatusText(longer.c_str(), out);
  ASSERT_EQ(out.size(), kMax);
  EXPECT_EQ(out, std::string(kMax - kEllipsis.size(), 'b') + std::string(kEllipsis));
  // A cut never splits a UTF-8 character: "é" (two bytes) across the cut goes whole.
  const std::string accented = std::string(kMax - kEllipsis.size() - 1, 'c') + "\xC3\xA9" + std::string(10, 'd');
  writeStatusText(accented.c_str(), out);
  EXPECT_EQ(out, std::string(kMax - kEllipsis.size() - 1, 'c') + std::string(kEllipsis));
  // Control characters become spaces; the message is one the bus accepts.
  writeStatusText("lost:\nno candidate\t", out);
  EXPECT_EQ(out, "lost: no candidate ");
  tracking::TrackResult r;
  r.box = tracking::Box{60.0, 40.0, 16.0, 16.0};
  r.status_text = longer.c_str();
  const auto m = toTipTrack(r, 1, 2, 3);
  EXPECT_EQ(m.status_text.size(), kMax);
  EXPECT_EQ(messaging::problemWith(m), "");
  writeStatusText(nullptr, out);
  EXPECT_EQ(out, "");
}

TEST(LcmConvert, AReceivedStatusTextTooLongOrWithControlCharactersIsRefusedNamingTheField) {
  auto m = mt::sampleTipTrack();
  constexpr int kMax = endoservo_lcm::tip_track_t::MAX_STATUS_TEXT_BYTES;
  m.status_text = std::string(kMax + 1, 'x');
  EXPECT_EQ(messaging::problemWith(m), "tip_track_t.status_text holds " + std::to_string(kMax + 1) +
                                           " bytes, more than its " + std::to_string(kMax));
  m.status_text = "lost\x1b[2J";
  EXPECT_EQ(messaging::problemWith(m), "tip_track_t.status_text: byte 4 is a control character (0x1b)");
  m.status_text = "re-trouv\xC3\xA9 apr\xC3\xA8s une perte";  // UTF-8 is text
  EXPECT_EQ(messaging::problemWith(m), "");
}

TEST(LcmConvert, TrackerInitBoxRoundTrips) {
  const tracking::Box box = tracking::Box::fromCorner(10.0, 20.0, 30.0, 8.0);
  const auto m = toTrackerInit(box, 5, 6, -1);
  EXPECT_EQ(messaging::problemWith(m), "");
  EXPECT_DOUBLE_EQ(m.box_left_px, 10.0);
  EXPECT_DOUBLE_EQ(m.box_top_px, 20.0);
  EXPECT_EQ(m.frame_sequence, -1);
  const tracking::Box back = boxFromLcm(m);
  EXPECT_DOUBLE_EQ(back.cx, box.cx);
  EXPECT_DOUBLE_EQ(back.cy, box.cy);
  EXPECT_DOUBLE_EQ(back.width, box.width);
  EXPECT_DOUBLE_EQ(back.height, box.height);
}

TEST(LcmConvert, AxisStateRoundTrips) {
  axes::SlaveState s;
  s.push_pull = {axes::AxisStatus::kFault, 12.5, -1.5, -2.0, true, 0x2310, "overcurrent", 0};
  s.rotation = {axes::AxisStatus::kLost, 90.0, 30.0, 45.0, false, 0, "heartbeat lost", 0};
  s.clamp_closed = true;
  s.bus_ok = false;
  s.bus_error = "bus-off";
  const auto m = toAxisState(s, 99);
  EXPECT_EQ(messaging::problemWith(m), "");
  EXPECT_EQ(m.utime, 99);
  const axes::SlaveState b = slaveStateFromLcm(m);
  for (auto [x, y] : {std::pair{&s.push_pull, &b.push_pull}, std::pair{&s.rotation, &b.rotation}}) {
    EXPECT_EQ(y->status, x->status);
    EXPECT_DOUBLE_EQ(y->position, x->position);
    EXPECT_DOUBLE_EQ(y->velocity, x->velocity);
    EXPECT_DOUBLE_EQ(y->commanded_velocity, x->commanded_velocity);
    EXPECT_EQ(y->limited, x->limited);
    EXPECT_EQ(y->fault_code, x->fault_code);
    EXPECT_EQ(y->fault_text, x->fault_text);
  }
  EXPECT_EQ(b.clamp_closed, s.clamp_closed);
  EXPECT_EQ(b.bus_ok, s.bus_ok);
  EXPECT_EQ(b.bus_error, s.bus_error);
  auto bad = m;
  bad.rotation_fault_code = 0x10000;
  EXPECT_THROW(slaveStateFromLcm(bad), ConversionError);
}

}  // namespace
}  // namespace endoservo::lcm_convert
