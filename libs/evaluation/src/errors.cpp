#include "endoservo/evaluation/errors.hpp"

namespace endoservo::evaluation {

namespace {
std::string located(const std::string& file, int line, const std::string& message) {
  std::string where = file;
  if (line > 0) where += ":" + std::to_string(line);
  return where + ": " + message;
}
}  // namespace

EvaluationError::EvaluationError(std::string file, int line, const std::string& message)
    : core::Error(located(file, line, message)),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

}  // namespace endoservo::evaluation
