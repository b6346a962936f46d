#pragma once
// Reading single tags out of a GDCM data set, with errors naming the file and the tag. Values
// are read from the element's bytes directly (little endian: the reader accepts no other
// transfer syntax), so a malformed length is an InvalidTag, never an assertion inside GDCM.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <gdcmDataSet.h>
#include <gdcmTag.h>

namespace endoservo::dicom::tags {

/// A tag with its keyword, for messages: "Rows (0028,0010)".
struct Named {
  uint16_t group;
  uint16_t element;
  const char* keyword;
  gdcm::Tag tag() const { return gdcm::Tag(group, element); }
  std::string text() const;
};

inline constexpr Named kTransferSyntaxUid{0x0002, 0x0010, "TransferSyntaxUID"};
inline constexpr Named kModality{0x0008, 0x0060, "Modality"};
inline constexpr Named kRecommendedDisplayFrameRate{0x0008, 0x2144, "RecommendedDisplayFrameRate"};
inline constexpr Named kCineRate{0x0018, 0x0040, "CineRate"};
inline constexpr Named kFrameTime{0x0018, 0x1063, "FrameTime"};
inline constexpr Named kFrameTimeVector{0x0018, 0x1065, "FrameTimeVector"};
inline constexpr Named kDistanceSourceToDetector{0x0018, 0x1110, "DistanceSourceToDetector"};
inline constexpr Named kDistanceSourceToPatient{0x0018, 0x1111, "DistanceSourceToPatient"};
inline constexpr Named kMagnificationFactor{0x0018, 0x1114, "EstimatedRadiographicMagnificationFactor"};
inline constexpr Named kImagerPixelSpacing{0x0018, 0x1164, "ImagerPixelSpacing"};
inline constexpr Named kSamplesPerPixel{0x0028, 0x0002, "SamplesPerPixel"};
inline constexpr Named kPhotometric{0x0028, 0x0004, "PhotometricInterpretation"};
inline constexpr Named kNumberOfFrames{0x0028, 0x0008, "NumberOfFrames"};
inline constexpr Named kRows{0x0028, 0x0010, "Rows"};
inline constexpr Named kColumns{0x0028, 0x0011, "Columns"};
inline constexpr Named kPixelSpacing{0x0028, 0x0030, "PixelSpacing"};
inline constexpr Named kBitsAllocated{0x0028, 0x0100, "BitsAllocated"};
inline constexpr Named kBitsStored{0x0028, 0x0101, "BitsStored"};
inline constexpr Named kPixelRepresentation{0x0028, 0x0103, "PixelRepresentation"};
inline constexpr Named kWindowCenter{0x0028, 0x1050, "WindowCenter"};
inline constexpr Named kWindowWidth{0x0028, 0x1051, "WindowWidth"};
inline constexpr Named kRescaleIntercept{0x0028, 0x1052, "RescaleIntercept"};
inline constexpr Named kRescaleSlope{0x0028, 0x1053, "RescaleSlope"};
inline constexpr Named kPixelData{0x7fe0, 0x0010, "PixelData"};

/// Reads tags of one data set, naming `file` in every error.
class TagReader {
 public:
  TagReader(const gdcm::DataSet& data_set, std::string file)
      : data_set_(data_set), file_(std::move(file)) {}

  /// The text of a string tag (CS, DS, IS, UI, ...), trimmed of padding; nullopt when the tag
  /// is absent or empty.
  std::optional<std::string> text(const Named& tag) const;
  /// A US tag (2 bytes); nullopt when absent. Throws InvalidTag for another length.
  std::optional<uint16_t> unsignedShort(const Named& tag) const;
  /// A US tag that must be present: throws MissingTag when it is not.
  uint16_t requiredUnsignedShort(const Named& tag) const;
  /// The numbers of a DS or IS tag ("0.2\0.2"); empty when absent. Throws InvalidTag for a
  /// value that is not a finite number.
  std::vector<double> numbers(const Named& tag) const;
  /// The first number of a DS or IS tag; nullopt when absent.
  std::optional<double> number(const Named& tag) const;

  [[noreturn]] void missing(const Named& tag, const std::string& why) const;
  [[noreturn]] void invalid(const Named& tag, const std::string& what) const;
  const std::string& file() const { return file_; }

 private:
  const gdcm::DataSet& data_set_;
  std::string file_;
};

}  // namespace endoservo::dicom::tags
