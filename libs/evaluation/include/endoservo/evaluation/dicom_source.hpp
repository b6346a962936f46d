#pragma once
// The frames of a DICOM cine run (dicom::CineReader) as a FrameSource, so that a run is
// tracked and scored as a folder or a video is.
#include <filesystem>
#include <memory>
#include <string>

#include "endoservo/dicom/cine_reader.hpp"
#include "endoservo/evaluation/sequence.hpp"

namespace endoservo::evaluation {

/// True if `file` is to be read as DICOM: it starts with the DICOM preamble, or its extension
/// is .dcm or .dicom (then a file that is not DICOM gets the DICOM reader's error).
bool isDicomFile(const std::filesystem::path& file);

class DicomFileSource : public FrameSource {
 public:
  /// Shares an open run (a source that loops reopens without reading the file again).
  explicit DicomFileSource(std::shared_ptr<const dicom::CineReader> run);
  bool next(cv::Mat& frame) override;
  int frameCount() const override { return run_->frameCount(); }
  std::string currentName() const override;
  const dicom::CineInfo& info() const { return run_->info(); }

 private:
  std::shared_ptr<const dicom::CineReader> run_;
  int next_index_ = 0;
};

}  // namespace endoservo::evaluation
