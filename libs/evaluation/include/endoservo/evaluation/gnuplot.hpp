#pragma once
// Plots are drawn by gnuplot (Debian's gnuplot-nox) from CSV files written beside them: the
// data stays readable and re-plottable with any tool, and the script that drew a PNG is kept
// next to it (`gnuplot plots.gp` draws it again).
#include <filesystem>
#include <string>

#include "endoservo/evaluation/errors.hpp"

namespace endoservo::evaluation {

/// gnuplot is missing, or ran and failed. file() is the script; the message names what failed
/// (the program not found, its exit status) and carries gnuplot's own error lines.
class PlotError : public EvaluationError {
 public:
  using EvaluationError::EvaluationError;
};

/// `text` as a gnuplot string literal (single quotes; a quote inside is doubled).
std::string gnuplotString(const std::string& text);

/// Writes `script` to `script_file`, then runs `gnuplot script_file` in the script's folder
/// and waits for it. gnuplot's messages go to `script_file` + ".log". Throws WriteError when
/// the script cannot be written, PlotError when gnuplot cannot be started or exits non-zero.
void runGnuplot(const std::filesystem::path& script_file, const std::string& script);

}  // namespace endoservo::evaluation
