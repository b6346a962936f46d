// The DICOM cine reader on files the fuzzer fills: the bytes are written to a file and opened
// with dicom::CineReader; a file that opens has every frame converted, each rows x columns
// 8-bit grey. A bad file throws dicom::DicomError naming it; anything else escaping is a
// finding.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "endoservo/dicom/cine_reader.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  static const fs::path file = endoservo::fuzz::scratchDir() / ("endoservo-fuzz-dicom-" + std::to_string(::getpid()) + ".dcm");
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const endoservo::dicom::CineReader run(file);
    const auto& info = run.info();
    if (info.frame_count < 1 || info.rows < 1 || info.columns < 1)
      throw std::logic_error("a run that opens has frames of some size");
    for (int i = 0; i < run.frameCount(); ++i) {
      const cv::Mat f = run.frame(i);
      if (f.type() != CV_8UC1 || f.rows != info.rows || f.cols != info.columns)
        throw std::logic_error("frame() returned something other than rows x columns grey");
    }
  } catch (const endoservo::dicom::DicomError&) {
  }
  return 0;
}
