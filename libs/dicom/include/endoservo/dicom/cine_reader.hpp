#pragma once
// A C-arm cine run read from one DICOM file: a multi-frame (or single-frame) XA or RF image,
// uncompressed (implicit or explicit VR little endian), monochrome, 8 or 16 bits allocated.
// The whole pixel data is read once when the file is opened (a 90-frame 640x480 run of 16-bit
// pixels is 55 MB); frame(i) then converts one frame to 8-bit grey.
//
// Grey levels (the same mapping for every frame of a run, so the tracker sees a steady
// contrast):
//   1. the stored value, masked to BitsStored (0028,0101) and sign-extended when
//      PixelRepresentation (0028,0103) is 1, goes through the modality rescale:
//      v = stored * RescaleSlope (0028,1053) + RescaleIntercept (0028,1052) (1 and 0 if absent);
//   2. with WindowCenter (0028,1050) and WindowWidth (0028,1051) (the first pair when there are
//      several), v maps to 0..255 by DICOM's linear VOI function (PS3.3 C.11.2.1.2);
//   3. without a window: 8-bit data with no rescale stays as stored; anything else maps the
//      run's smallest to largest v linearly onto 0..255;
//   4. MONOCHROME1 (0 = white) is inverted, so the output always reads as MONOCHROME2
//      (0 = black).
//
// Pixel spacing (mm per px, at the patient where the tags allow):
//   ImagerPixelSpacing (0018,1164), the spacing at the detector, divided by the magnification:
//   EstimatedRadiographicMagnificationFactor (0018,1114) if present, else
//   DistanceSourceToDetector (0018,1110) / DistanceSourceToPatient (0018,1111) if both are;
//   ImagerPixelSpacing uncorrected when neither is; PixelSpacing (0028,0030) when there is no
//   ImagerPixelSpacing; unknown (0) when there is neither, or when rows and columns differ by
//   more than 1 % (one number cannot stand for both). CineInfo::spacing_source says which.
//
// Frame time (ms between frames): FrameTime (0018,1063); else FrameTimeVector (0018,1065),
// whose mean increment over frames 2..n is taken; else 1000 / CineRate (0018,0040); else
// 1000 / RecommendedDisplayFrameRate (0008,2144); unknown (0) when none is present.
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/dicom/error.hpp"

namespace endoservo::dicom {

/// Which tags the pixel spacing came from.
enum class SpacingSource {
  kNone,                           ///< no spacing tag (or non-square pixels): spacing 0
  kImagerCorrectedByFactor,        ///< ImagerPixelSpacing / EstimatedRadiographicMagnificationFactor
  kImagerCorrectedByDistances,     ///< ImagerPixelSpacing * DistanceSourceToPatient / DistanceSourceToDetector
  kImagerUncorrected,              ///< ImagerPixelSpacing, no magnification tags
  kPixelSpacing,                   ///< PixelSpacing (0028,0030)
};

/// "ImagerPixelSpacing (0018,1164) / EstimatedRadiographicMagnificationFactor (0018,1114) 1.2"
/// and the like: the tags, for messages and the apps' output.
std::string describe(SpacingSource source);

/// What a run's tags say, checked when the file is opened.
struct CineInfo {
  std::string file;
  std::string modality;               ///< "XA" or "RF"
  std::string transfer_syntax_uid;    ///< 1.2.840.10008.1.2 or 1.2.840.10008.1.2.1
  std::string photometric;            ///< MONOCHROME1 or MONOCHROME2
  int rows = 0;
  int columns = 0;
  int frame_count = 0;                ///< NumberOfFrames (0028,0008); 1 when absent
  int bits_allocated = 0;             ///< 8 or 16
  int bits_stored = 0;
  bool signed_pixels = false;         ///< PixelRepresentation 1
  double frame_time_ms = 0.0;         ///< 0: unknown (no timing tag)
  std::string frame_time_source;      ///< the tag it came from, "" when unknown
  double pixel_spacing_mm = 0.0;      ///< mm per px; 0: unknown
  SpacingSource spacing_source = SpacingSource::kNone;
  std::string spacing_text;           ///< how the spacing was found, with the values
  std::string grey_mapping;           ///< how stored values became 0..255, with the values
};

class CineReader {
 public:
  /// Reads and checks the file. Throws NotDicom, UnsupportedTransferSyntax, WrongModality,
  /// MissingTag, InvalidTag or FrameCountMismatch, each naming the file and what. The file is
  /// parsed first in a forked child (GDCM may abort on a malformed file: docs/dicom.md), so
  /// open runs before a program starts threads that hold locks the child could need.
  explicit CineReader(const std::filesystem::path& file);
  ~CineReader();
  CineReader(const CineReader&) = delete;
  CineReader& operator=(const CineReader&) = delete;

  const CineInfo& info() const { return info_; }
  int frameCount() const { return info_.frame_count; }
  /// Frame `index` (0-based) as 8-bit grey, rows x columns (CV_8UC1). Throws
  /// std::out_of_range for an index outside 0..frameCount()-1 (a caller's bug).
  cv::Mat frame(int index) const;

 private:
  CineInfo info_;
  std::vector<uint8_t> pixel_data_;  ///< the whole pixel data element, as stored
  std::vector<uint8_t> grey_lut_;    ///< stored word (8 or 16 bits) -> output grey level
};

/// True if `file` starts like a DICOM file: 128 bytes of preamble then "DICM". Cheap; used to
/// pick the reader by content before the extension.
bool looksLikeDicom(const std::filesystem::path& file);

}  // namespace endoservo::dicom
