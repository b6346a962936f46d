// Writes the seed corpus of every fuzz target: `fuzz_make_seeds CORPUS_DIR CONFIG_DIR`.
// Seeds are small valid inputs (the fuzzer mutates from there): one message of every LCM
// type, raw and JPEG frames, the CAN traffic of a bring-up with an EMCY and an error frame,
// the shipped config files with overrides, box files, a one-frame sequence and small DICOM
// cine runs (8 and 16 bits, a compressed syntax, a wrong modality, too many frames). Re-run it when
// a format changes; inputs the fuzzers found stay beside the seeds.
#include <linux/can.h>
#include <linux/can/error.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "dicom_test_files.hpp"
#include "endoservo/messaging/frame_codec.hpp"
#include "messages_for_tests.hpp"

namespace {
namespace fs = std::filesystem;
using Bytes = std::vector<uint8_t>;

fs::path g_root;

void write(const std::string& target, const std::string& name, const Bytes& bytes) {
  fs::create_directories(g_root / target);
  std::ofstream out(g_root / target / name, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}
void write(const std::string& target, const std::string& name, const std::string& text) {
  write(target, name, Bytes(text.begin(), text.end()));
}

// --- dicom: whole files, written with GDCM ---------------------------------------------------
void dicomSeed(const std::string& name, const endoservo::dicom::testing::CineFile& cine) {
  fs::create_directories(g_root / "dicom");
  endoservo::dicom::testing::writeCine(g_root / "dicom" / name, cine);
}

void dicomSeeds() {
  using endoservo::dicom::testing::CineFile;
  CineFile eight;
  eight.frames = endoservo::dicom::testing::movingSquare8(2, {8, 6});
  eight.tags.push_back({0x0018, 0x1164, "DS", "0.3\\0.3"});
  eight.tags.push_back({0x0018, 0x1114, "DS", "1.2"});
  dicomSeed("xa_8bit", eight);
  CineFile implicit = eight;
  implicit.transfer_syntax_uid = "1.2.840.10008.1.2";
  dicomSeed("xa_8bit_implicit", implicit);
  CineFile sixteen;
  sixteen.frames = {cv::Mat(4, 4, CV_16UC1, cv::Scalar(1000)), cv::Mat(4, 4, CV_16UC1, cv::Scalar(3000))};
  sixteen.bits_stored = 12;
  sixteen.photometric = "MONOCHROME1";
  sixteen.tags = {{0x0018, 0x1065, "DS", "0\\40"}, {0x0028, 0x1050, "DS", "2000"}, {0x0028, 0x1051, "DS", "1000"},
                  {0x0028, 0x1053, "DS", "1.5"}, {0x0018, 0x1110, "DS", "1000"}, {0x0018, 0x1111, "DS", "800"}};
  dicomSeed("rf_16bit_windowed", sixteen);
  CineFile jpeg = eight;
  jpeg.transfer_syntax_uid = "1.2.840.10008.1.2.4.50";
  jpeg.encapsulated = true;
  dicomSeed("jpeg_baseline", jpeg);
  CineFile ct = eight;
  ct.modality = "CT";
  dicomSeed("modality_ct", ct);
  CineFile more = eight;
  more.number_of_frames = 5;
  dicomSeed("more_frames_than_data", more);
}

template <typename T>
Bytes encoded(uint8_t which, const T& m) {
  Bytes b(1 + static_cast<size_t>(m.getEncodedSize()));
  b[0] = which;
  m.encode(b.data() + 1, 0, m.getEncodedSize());
  return b;
}

/// A frame in fuzz_input.hpp's takeFrame layout: id (2 bytes, little-endian), length, data.
void addFrame(Bytes& out, uint16_t id, std::initializer_list<uint8_t> data, uint8_t gap_ms = 0,
              bool with_gap = false) {
  out.push_back(static_cast<uint8_t>(id & 0xFF));
  out.push_back(static_cast<uint8_t>(id >> 8));
  out.push_back(static_cast<uint8_t>(data.size()));
  out.insert(out.end(), data.begin(), data.end());
  if (with_gap) out.push_back(gap_ms);
}

Bytes kernelFrame(canid_t id, std::initializer_list<uint8_t> data) {
  struct can_frame k {};
  k.can_id = id;
  k.can_dlc = static_cast<uint8_t>(data.size());
  if (data.size() > 0) std::memcpy(k.data, data.begin(), data.size());
  Bytes b(sizeof k);
  std::memcpy(b.data(), &k, sizeof k);
  return b;
}

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Bytes imageFile(const char* ext, int channels) {
  cv::Mat m(12, 16, channels == 1 ? CV_8UC1 : CV_8UC3);
  cv::randu(m, 0, 255);
  std::vector<uint8_t> buf;
  cv::imencode(ext, m, buf);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  namespace mt = endoservo::messaging::testing;
  namespace msg = endoservo::messaging;
  if (argc != 3) return 2;
  g_root = argv[1];
  const fs::path config_dir = argv[2];

  // --- lcm_messages: [type][encoded message], every type ------------------------------------
  write("lcm_messages", "frame_raw", encoded(0, mt::sampleFrame()));
  {
    endoservo_lcm::frame_t jpeg{};
    cv::Mat grey(12, 16, CV_8UC1, cv::Scalar(90));
    msg::FrameEncodeOptions o;
    o.encoding = msg::FrameEncoding::kJpeg;
    msg::encodeFrame(grey, 1, 2, "seed", o, jpeg);
    write("lcm_messages", "frame_jpeg", encoded(0, jpeg));
  }
  write("lcm_messages", "master_command", encoded(1, mt::sampleMasterCommand()));
  write("lcm_messages", "force_reading", encoded(2, mt::sampleForce()));
  write("lcm_messages", "tip_track", encoded(3, mt::sampleTipTrack()));
  write("lcm_messages", "target", encoded(4, mt::sampleTarget()));
  write("lcm_messages", "tracker_init", encoded(5, mt::sampleTrackerInit()));
  write("lcm_messages", "axis_command", encoded(6, mt::sampleAxisCommand()));
  write("lcm_messages", "axis_state", encoded(7, mt::sampleAxisState()));
  write("lcm_messages", "servo_status", encoded(8, mt::sampleServoStatus()));
  write("lcm_messages", "force_feedback", encoded(9, mt::sampleForceFeedback()));
  write("lcm_messages", "tip_truth", encoded(10, mt::sampleTipTruth()));

  // --- frame_codec: [small?][w][small?][h][small?][stride u16][format][encoding][data] ------
  {
    Bytes raw = {0, 4, 0, 3, 0, 6, 0, 1, 0};
    for (int i = 0; i < 18; ++i) raw.push_back(static_cast<uint8_t>(i * 10));
    write("frame_codec", "grey_raw_padded", raw);
    Bytes bgr = {0, 2, 0, 2, 0, 6, 0, 3, 0};
    for (int i = 0; i < 12; ++i) bgr.push_back(static_cast<uint8_t>(i * 20));
    write("frame_codec", "bgr_raw", bgr);
    for (int channels : {1, 3}) {
      Bytes jpeg = {0, 16, 0, 12, 0, 0, 0, static_cast<uint8_t>(channels == 1 ? 1 : 3), 1};
      const Bytes file = imageFile(".jpg", channels);
      jpeg.insert(jpeg.end(), file.begin(), file.end());
      write("frame_codec", channels == 1 ? "grey_jpeg" : "bgr_jpeg", jpeg);
    }
  }

  // --- can_frames: kernel frames, error frames, candump text, filter lists -------------------
  write("can_frames", "heartbeat", kernelFrame(0x701, {0x05}));
  write("can_frames", "extended", kernelFrame(CAN_EFF_FLAG | 0x1ABCDEF, {1, 2, 3, 4, 5, 6, 7, 8}));
  write("can_frames", "remote", kernelFrame(CAN_RTR_FLAG | 0x123, {}));
  write("can_frames", "error_busoff", kernelFrame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}));
  write("can_frames", "error_controller",
        kernelFrame(CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_PROT, {0, CAN_ERR_CRTL_RX_PASSIVE, CAN_ERR_PROT_BIT, 0, 0, 0, 0, 0}));
  write("can_frames", "text_frame", std::string("123#DEADBEEF"));
  write("can_frames", "text_filters", std::string("701:7FF,180:780,~200:700"));

  // --- canopen_master: frames a drive sends -----------------------------------------------
  {
    Bytes b;
    addFrame(b, 0x701, {0x00});                                      // boot-up
    addFrame(b, 0x581, {0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0});         // SDO download ack
    addFrame(b, 0x581, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0});   // SDO upload: statusword
    addFrame(b, 0x181, {0x37, 0x02});                                // TPDO1 statusword
    addFrame(b, 0x281, {0x10, 0x00, 0x00, 0x00, 0x80, 0x0C, 0, 0});   // TPDO2 position, velocity
    addFrame(b, 0x701, {0x05});                                      // heartbeat operational
    addFrame(b, 0x081, {0x10, 0x23, 0x01, 0, 0, 0, 0, 0});            // EMCY overcurrent
    addFrame(b, 0x581, {0x80, 0x00, 0x60, 0x00, 0x00, 0x00, 0x02, 0x06});  // SDO abort
    addFrame(b, 0x702, {0x7F});                                      // pre-operational
    addFrame(b, 0x7FF, {0x40, 0, 0, 0, 0, 0, 0, 0xEE});               // an error frame
    write("canopen_master", "bring_up", b);
  }
  // --- canopen_drive: frames a master sends, each followed by a gap in ms -------------------
  {
    Bytes b;
    addFrame(b, 0x000, {0x81, 0x01}, 5, true);                          // NMT reset node
    addFrame(b, 0x601, {0x2B, 0x17, 0x10, 0x00, 0x32, 0x00, 0, 0}, 1, true);  // 0x1017 = 50 ms
    addFrame(b, 0x601, {0x23, 0x16, 0x10, 0x01, 0x96, 0x00, 0x7F, 0x00}, 1, true);  // 0x1016:1
    addFrame(b, 0x601, {0x2F, 0x60, 0x60, 0x00, 0x03, 0, 0, 0}, 1, true);  // 0x6060 = 3
    addFrame(b, 0x601, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}, 1, true);   // read statusword
    addFrame(b, 0x000, {0x01, 0x01}, 1, true);                          // NMT start
    addFrame(b, 0x77F, {0x05}, 20, true);                               // terminal heartbeat
    addFrame(b, 0x201, {0x06, 0x00, 0, 0, 0, 0}, 5, true);              // shutdown
    addFrame(b, 0x201, {0x07, 0x00, 0, 0, 0, 0}, 5, true);              // switch on
    addFrame(b, 0x201, {0x0F, 0x00, 0x80, 0x0C, 0, 0}, 20, true);       // enable, 3200 inc/s
    addFrame(b, 0x77F, {0x05}, 200, true);                              // then heartbeat lost
    write("canopen_drive", "enable_and_move", b);
  }

  // --- config: the shipped files, with overrides ------------------------------------------
  write("config", "supervisor", readText(config_dir / "supervisor.yaml") +
                                    "\n--set\nsupervisor.force_hard_limit_n=1.2\nsupervisor.max_push_mm_s=nan");
  write("config", "tracker", readText(config_dir / "tracker.yaml") + "\n--set\ntracker.kernel=uniform\ntracker.epsilon=0.2");
  write("config", "axes", readText(config_dir / "axes.yaml") + "\n--set\ncanopen.heartbeat_missed_periods=3");
  write("config", "messaging", readText(config_dir / "messaging.yaml") + "\n--set\nmessaging.lcm_url=memq://");
  write("config", "typo", std::string("supervisor:\n  master_timeout_ms: 100\n  frame_timeot_ms: 150\n"));

  // --- box_files ----------------------------------------------------------------------------
  write("box_files", "otb", std::string("198,214,34,81\n197,214,34,81\n195 214 34 81\n"));
  write("box_files", "bad", std::string("1,2,3\nnan,1,2,3\n1,2,0,4\n\n1,1,1,1"));
  write("box_files", "one", std::string("10.5,20.25,30,40"));

  // --- sequence: [n][kind][length u16][bytes]... then ground truth -------------------------
  {
    Bytes b = {1, 0};
    const Bytes png = imageFile(".png", 1);
    b.push_back(static_cast<uint8_t>(png.size() & 0xFF));
    b.push_back(static_cast<uint8_t>(png.size() >> 8));
    b.insert(b.end(), png.begin(), png.end());
    const std::string gt = "2,2,4,4\n";
    b.insert(b.end(), gt.begin(), gt.end());
    write("sequence", "one_png", b);
    Bytes c = {2, 1};
    const Bytes jpg = imageFile(".jpg", 3);
    c.push_back(static_cast<uint8_t>(jpg.size() & 0xFF));
    c.push_back(static_cast<uint8_t>(jpg.size() >> 8));
    c.insert(c.end(), jpg.begin(), jpg.end());
    c.push_back(2);
    const std::string pgm = "P5\n4 4\n255\n0123456789abcdef";
    c.push_back(static_cast<uint8_t>(pgm.size()));
    c.push_back(0);
    c.insert(c.end(), pgm.begin(), pgm.end());
    const std::string gt2 = "1,1,2,2\n2,2,2,2\n";
    c.insert(c.end(), gt2.begin(), gt2.end());
    write("sequence", "jpg_and_pgm", c);
  }
  dicomSeeds();
  return 0;
}
