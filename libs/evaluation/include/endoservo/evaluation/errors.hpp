#pragma once
// Errors of the evaluation library. Every one names the file it is about and, where it makes
// sense, the 1-based line, so a bad sequence is fixed by reading the message alone.
#include <stdexcept>
#include <string>

#include "endoservo/core/error.hpp"

namespace endoservo::evaluation {

/// Root of this library's errors. what() reads "<file>:<line>: <message>" (or "<file>: ..."
/// when no line applies).
class EvaluationError : public core::Error {
 public:
  EvaluationError(std::string file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }  ///< 1-based; 0 when no line applies
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string message_;
};

/// A folder or file that does not exist or cannot be opened (missing `img/`, no frames, ...).
class MissingInput : public EvaluationError {
 public:
  using EvaluationError::EvaluationError;
};

/// A frame that cannot be decoded, or whose size differs from the sequence's first frame.
class UnreadableFrame : public EvaluationError {
 public:
  using EvaluationError::EvaluationError;
};

/// A ground-truth or box line that is not four finite numbers separated by commas or spaces.
class MalformedBox : public EvaluationError {
 public:
  using EvaluationError::EvaluationError;
};

/// A box with zero or negative size, or one that does not fit the image it belongs to.
class InvalidBox : public EvaluationError {
 public:
  using EvaluationError::EvaluationError;
};

/// A file that cannot be written (boxes, plots, CSV).
class WriteError : public EvaluationError {
 public:
  using EvaluationError::EvaluationError;
};

}  // namespace endoservo::evaluation
