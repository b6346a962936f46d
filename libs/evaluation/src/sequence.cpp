#include "endoservo/evaluation/sequence.hpp"

#include <algorithm>
#include <cctype>
#include <system_error>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "endoservo/evaluation/errors.hpp"

namespace fs = std::filesystem;

namespace endoservo::evaluation {

namespace {

const char* const kImageFolder = "img";
const char* const kGroundTruthFile = "groundtruth.txt";

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string sizeText(const cv::Size& s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

void checkSameSize(const cv::Mat& frame, cv::Size& first_size, const std::string& name) {
  if (first_size.empty()) {
    first_size = frame.size();
  } else if (frame.size() != first_size) {
    throw UnreadableFrame(name, 0,
                          "frame is " + sizeText(frame.size()) + ", the sequence's first frame is " +
                              sizeText(first_size));
  }
}

// Converts whatever a decoder gave into the two formats the tracker's viewOf() takes.
cv::Mat toGreyOrBgr8(const cv::Mat& decoded, const std::string& name) {
  if (decoded.depth() != CV_8U) {
    throw UnreadableFrame(name, 0, "frame is not 8 bits per channel");
  }
  if (decoded.channels() == 1 || decoded.channels() == 3) return decoded;
  throw UnreadableFrame(name, 0,
                        "frame has " + std::to_string(decoded.channels()) +
                            " channels, expected 1 (grey) or 3 (colour)");
}

}  // namespace

bool isFrameFile(const fs::path& file) {
  const std::string ext = lower(file.extension().string());
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".ppm";
}

bool isSequenceFolder(const fs::path& folder) {
  std::error_code ec;
  return fs::is_directory(folder / kImageFolder, ec);
}

SequenceFolder openSequenceFolder(const fs::path& folder, BoxOrigin origin,
                                  GroundTruth ground_truth) {
  std::error_code ec;
  if (!fs::exists(folder, ec)) throw MissingInput(folder.string(), 0, "no such folder");
  if (!fs::is_directory(folder, ec)) throw MissingInput(folder.string(), 0, "not a folder");
  const fs::path img = folder / kImageFolder;
  if (!fs::is_directory(img, ec)) {
    throw MissingInput(img.string(), 0, "sequence folder has no img/ subfolder of frames");
  }
  SequenceFolder seq;
  seq.folder = folder;
  seq.name = fs::absolute(folder).lexically_normal().filename().string();
  if (seq.name.empty()) seq.name = fs::absolute(folder).lexically_normal().parent_path().filename().string();
  for (const auto& entry : fs::directory_iterator(img, ec)) {
    if (entry.is_regular_file() && isFrameFile(entry.path())) seq.frame_files.push_back(entry.path());
  }
  if (ec) throw MissingInput(img.string(), 0, "cannot list folder: " + ec.message());
  std::sort(seq.frame_files.begin(), seq.frame_files.end());
  if (seq.frame_files.empty()) {
    throw MissingInput(img.string(), 0, "no frames (PNG, JPEG, PGM or PPM files) in folder");
  }
  seq.ground_truth_file = folder / kGroundTruthFile;
  if (!fs::exists(seq.ground_truth_file, ec)) {
    if (ground_truth == GroundTruth::kRequired) {
      throw MissingInput(seq.ground_truth_file.string(), 0,
                         "no ground truth (needed for the first box and the metrics)");
    }
    return seq;
  }
  seq.ground_truth = readBoxFile(seq.ground_truth_file.string(), origin);
  if (seq.ground_truth.size() != seq.frame_files.size()) {
    const int line = static_cast<int>(std::min(seq.ground_truth.size(), seq.frame_files.size())) + 1;
    throw MalformedBox(seq.ground_truth_file.string(), line,
                       "ground truth has " + std::to_string(seq.ground_truth.size()) +
                           " boxes for " + std::to_string(seq.frame_files.size()) +
                           " frames in " + img.string());
  }
  return seq;
}

std::vector<fs::path> findSequenceFolders(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw MissingInput(path.string(), 0, "no such folder");
  if (!fs::is_directory(path, ec)) throw MissingInput(path.string(), 0, "not a folder");
  if (isSequenceFolder(path)) return {path};
  std::vector<fs::path> found;
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    if (entry.is_directory() && isSequenceFolder(entry.path())) found.push_back(entry.path());
  }
  std::sort(found.begin(), found.end());
  if (found.empty()) {
    throw MissingInput(path.string(), 0,
                       "neither a sequence folder (with img/) nor a folder of sequence folders");
  }
  return found;
}

cv::Mat readFrame(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw MissingInput(file.string(), 0, "no such frame file");
  // ANYCOLOR keeps grey files grey and colour files colour; depth is converted to 8 bits.
  cv::Mat decoded;
  try {
    decoded = cv::imread(file.string(), cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw UnreadableFrame(file.string(), 0, std::string("cannot decode frame: ") + e.what());
  }
  if (decoded.empty()) {
    throw UnreadableFrame(file.string(), 0, "cannot decode frame (corrupt or not an image)");
  }
  return toGreyOrBgr8(decoded, file.string());
}

ImageFilesSource::ImageFilesSource(std::vector<fs::path> files) : files_(std::move(files)) {}

bool ImageFilesSource::next(cv::Mat& frame) {
  if (next_index_ >= files_.size()) return false;
  const fs::path& file = files_[next_index_++];
  frame = readFrame(file);
  checkSameSize(frame, first_size_, file.string());
  return true;
}

std::string ImageFilesSource::currentName() const {
  if (next_index_ == 0) return files_.empty() ? std::string("<no frames>") : files_[0].string();
  return files_[next_index_ - 1].string();
}

struct VideoFileSource::Capture {
  cv::VideoCapture capture;
};

VideoFileSource::VideoFileSource(const fs::path& file)
    : file_(file), capture_(std::make_unique<Capture>()) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw MissingInput(file.string(), 0, "no such video file");
  if (!capture_->capture.open(file.string(), cv::CAP_FFMPEG) || !capture_->capture.isOpened()) {
    throw UnreadableFrame(file.string(), 0, "cannot open as a video (unknown format or corrupt)");
  }
  const double count = capture_->capture.get(cv::CAP_PROP_FRAME_COUNT);
  frame_count_ = count > 0 ? static_cast<int>(count) : -1;
}

VideoFileSource::~VideoFileSource() = default;

bool VideoFileSource::next(cv::Mat& frame) {
  cv::Mat decoded;
  if (!capture_->capture.read(decoded) || decoded.empty()) {
    if (frames_read_ == 0) {
      throw UnreadableFrame(file_.string(), 0, "video holds no decodable frame");
    }
    return false;
  }
  ++frames_read_;
  frame = toGreyOrBgr8(decoded, currentName());
  checkSameSize(frame, first_size_, currentName());
  return true;
}

std::string VideoFileSource::currentName() const {
  return file_.string() + " frame " + std::to_string(std::max(frames_read_, 1));
}

}  // namespace endoservo::evaluation
