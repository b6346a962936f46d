#pragma once
// The DICOM library's errors: one root (dicom::DicomError) carrying the file and what is wrong
// with it, and a child per kind of bad file so that callers and tests can tell them apart.
// what() reads "dicom: <file>: <message>".
#include <string>

#include "endoservo/core/error.hpp"

namespace endoservo::dicom {

class DicomError : public core::Error {
 public:
  DicomError(std::string file, const std::string& message);
  const std::string& file() const noexcept { return file_; }
  const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  std::string message_;
};

/// The file does not exist, cannot be read, or is not DICOM at all (or is cut short before its
/// data set could be parsed).
class NotDicom : public DicomError {
 public:
  using DicomError::DicomError;
};

/// A transfer syntax whose pixel data is compressed (encapsulated: JPEG, JPEG 2000, RLE, ...)
/// or otherwise not read here (deflated, big endian). The message names the UID.
class UnsupportedTransferSyntax : public DicomError {
 public:
  using DicomError::DicomError;
};

/// A modality other than XA (X-ray angiography) or RF (radio fluoroscopy); the message names it.
class WrongModality : public DicomError {
 public:
  using DicomError::DicomError;
};

/// A tag the reader needs is absent or empty; the message names it with its (group,element).
class MissingTag : public DicomError {
 public:
  using DicomError::DicomError;
};

/// A tag holds a value that cannot be used (Rows 0, BitsAllocated 12, a spacing of -1, ...).
class InvalidTag : public DicomError {
 public:
  using DicomError::DicomError;
};

/// NumberOfFrames (0028,0008) and the pixel data's length disagree (a truncated file, or a
/// header that promises more frames than it holds).
class FrameCountMismatch : public DicomError {
 public:
  using DicomError::DicomError;
};

}  // namespace endoservo::dicom
