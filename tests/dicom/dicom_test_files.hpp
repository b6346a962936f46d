#pragma once
// Writing DICOM files in the tests themselves, with GDCM, so that every case (a multi-frame XA
// run from a sequence's frames, 16-bit windows, a compressed transfer syntax, a wrong modality,
// a header that promises more frames than it holds) is built from code, never a stored blob.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace endoservo::dicom::testing {

/// A tag written as text with its VR ("DS", "IS", "CS", ...), e.g. {0x0018, 0x1164, "DS", "0.2\\0.2"}.
struct TextTag {
  uint16_t group;
  uint16_t element;
  std::string vr;
  std::string value;
};

struct CineFile {
  std::vector<cv::Mat> frames;        ///< all CV_8UC1 or all CV_16UC1, the same size
  std::string modality = "XA";        ///< "" leaves Modality out
  std::string transfer_syntax_uid = "1.2.840.10008.1.2.1";  ///< explicit VR little endian
  std::string photometric = "MONOCHROME2";
  std::optional<int> number_of_frames;  ///< written instead of frames.size() when set
  bool write_number_of_frames = true;
  int bits_stored = 0;                ///< 0: the bits allocated
  bool signed_pixels = false;
  bool leave_out_rows = false;
  int bits_allocated_override = 0;    ///< a wrong BitsAllocated, written as is
  bool encapsulated = false;          ///< pixel data as fragments (for compressed syntaxes)
  std::vector<TextTag> tags = {{0x0018, 0x1063, "DS", "66.667"}};  ///< FrameTime 15 fps
};

/// Writes `cine` to `file`; throws std::runtime_error when GDCM cannot.
void writeCine(const std::filesystem::path& file, const CineFile& cine);

/// `n` 8-bit frames of `size` with a bright square moving one pixel right per frame over a
/// gradient: every frame differs and every grey level shows up.
std::vector<cv::Mat> movingSquare8(int n, cv::Size size);

/// Cuts `file` to its first `bytes` bytes.
void truncate(const std::filesystem::path& file, uintmax_t bytes);

}  // namespace endoservo::dicom::testing
