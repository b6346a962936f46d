#include "endoservo/dicom/error.hpp"

namespace endoservo::dicom {

DicomError::DicomError(std::string file, const std::string& message)
    : core::Error("dicom: " + file + ": " + message), file_(std::move(file)), message_(message) {}

}  // namespace endoservo::dicom
