// The sequence reader on folders the fuzzer fills: a groundtruth.txt and up to three frame
// files (PNG, JPEG or PGM bytes of any content) in img/, opened with openSequenceFolder and
// every frame decoded with readFrame. A bad file throws EvaluationError naming it; a frame
// that decodes is 8-bit grey or BGR. Input: [n frames][per frame: kind, length (2 bytes), bytes]
// then the ground-truth text.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "endoservo/evaluation/errors.hpp"
#include "endoservo/evaluation/sequence.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace ev = endoservo::evaluation;
  namespace fs = std::filesystem;
  static const fs::path root = endoservo::fuzz::scratchDir() / ("endoservo-fuzz-seq-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "img");
  endoservo::fuzz::Input in(data, size);
  const int frames = in.take<uint8_t>() % 4;
  static const char* const kExtensions[] = {".png", ".jpg", ".pgm", ".txt"};
  for (int i = 0; i < frames; ++i) {
    const char* ext = kExtensions[in.take<uint8_t>() % 4];
    const std::vector<uint8_t> bytes = in.takeBytes(in.take<uint16_t>());
    std::ofstream out(root / "img" / ("000" + std::to_string(i) + ext), std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  {
    const std::vector<uint8_t> gt = in.rest();
    std::ofstream out(root / "groundtruth.txt", std::ios::binary);
    out.write(reinterpret_cast<const char*>(gt.data()), static_cast<std::streamsize>(gt.size()));
  }
  try {
    const ev::SequenceFolder seq = ev::openSequenceFolder(root, ev::BoxOrigin::kOneBased);
    if (seq.ground_truth.size() != seq.frame_files.size())
      throw std::logic_error("ground truth and frames differ in number");
    for (const fs::path& f : seq.frame_files) {
      const cv::Mat m = ev::readFrame(f);
      if (m.depth() != CV_8U || (m.channels() != 1 && m.channels() != 3))
        throw std::logic_error("readFrame returned neither 8-bit grey nor BGR");
    }
  } catch (const ev::EvaluationError&) {
  }
  return 0;
}
