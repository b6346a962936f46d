#include "endoservo/evaluation/dicom_source.hpp"

#include <algorithm>
#include <cctype>

namespace endoservo::evaluation {

bool isDicomFile(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".dcm" || ext == ".dicom" || dicom::looksLikeDicom(file);
}

DicomFileSource::DicomFileSource(std::shared_ptr<const dicom::CineReader> run) : run_(std::move(run)) {}

bool DicomFileSource::next(cv::Mat& frame) {
  if (next_index_ >= run_->frameCount()) return false;
  frame = run_->frame(next_index_++);
  return true;
}

std::string DicomFileSource::currentName() const {
  return run_->info().file + " frame " + std::to_string(std::max(next_index_, 1));
}

}  // namespace endoservo::evaluation
