#include "endoservo/evaluation/gnuplot.hpp"

#include <spawn.h>
#include <fcntl.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;

namespace endoservo::evaluation {

namespace {

// How many of gnuplot's last message lines a PlotError carries: enough for the line of the
// script it stopped at and its complaint.
constexpr int kLogLinesInError = 6;

std::string lastLines(const fs::path& file, int count) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  std::string out;
  const size_t first = lines.size() > static_cast<size_t>(count) ? lines.size() - count : 0;
  for (size_t i = first; i < lines.size(); ++i) out += (out.empty() ? "" : "\n") + lines[i];
  return out;
}

// gnuplot's exit status, or throws PlotError when it cannot be started.
int spawnGnuplot(const fs::path& script_file, const fs::path& log_file) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  const std::string program = "gnuplot";
  const std::string script = script_file.filename().string();
  std::vector<char*> argv = {const_cast<char*>(program.c_str()), const_cast<char*>(script.c_str()), nullptr};
  // gnuplot resolves the script's relative file names (the CSV, the PNG) from its folder.
  const fs::path folder = script_file.parent_path().empty() ? fs::path(".") : script_file.parent_path();
  const std::string cd = folder.string();
  posix_spawn_file_actions_addchdir_np(&actions, cd.c_str());
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc == ENOENT) {
    throw PlotError(script_file.string(), 0,
                    "gnuplot is not installed (apt-get install gnuplot-nox; scripts/install-deps.sh installs it)");
  }
  if (rc != 0) throw PlotError(script_file.string(), 0, std::string("cannot start gnuplot: ") + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw PlotError(script_file.string(), 0, std::string("waitpid on gnuplot: ") + std::strerror(errno));
  }
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WEXITSTATUS(status);
}

}  // namespace

std::string gnuplotString(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("''") : std::string(1, c);
  return quoted + "'";
}

void runGnuplot(const fs::path& script_file, const std::string& script) {
  {
    std::ofstream out(script_file);
    if (!out) throw WriteError(script_file.string(), 0, std::string("cannot create file: ") + std::strerror(errno));
    out << script;
    out.flush();
    if (!out) throw WriteError(script_file.string(), 0, "write failed");
  }
  const fs::path log_file = script_file.string() + ".log";
  const int status = spawnGnuplot(script_file, log_file);
  if (status != 0) {
    std::ostringstream what;
    what << "gnuplot exited with status " << status << " (its messages: " << log_file.string() << ")";
    const std::string log = lastLines(log_file, kLogLinesInError);
    if (!log.empty()) what << ":\n" << log;
    throw PlotError(script_file.string(), 0, what.str());
  }
}

}  // namespace endoservo::evaluation
