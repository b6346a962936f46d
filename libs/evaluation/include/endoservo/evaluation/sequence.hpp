#pragma once
// Reading the sequences the tracker is evaluated on: a folder with `img/` (frames sorted by
// name: PNG, JPEG or PGM) and `groundtruth.txt`, or a video file with an initial box. Frames
// are decoded one at a time, so a long sequence never sits in memory.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/tracking/types.hpp"

namespace endoservo::evaluation {

/// What a sequence folder holds, read and checked by openSequenceFolder().
struct SequenceFolder {
  std::string name;                          ///< the folder's own name
  std::filesystem::path folder;
  std::vector<std::filesystem::path> frame_files;  ///< img/* sorted by name
  std::filesystem::path ground_truth_file;   ///< folder/groundtruth.txt (may not exist)
  std::vector<tracking::Box> ground_truth;   ///< empty when the file is absent and optional
};

enum class GroundTruth { kRequired, kOptional };

/// File extensions taken as frames (compared case-insensitively).
bool isFrameFile(const std::filesystem::path& file);

/// True if `folder` has an `img/` subfolder.
bool isSequenceFolder(const std::filesystem::path& folder);

/// Lists and checks a sequence folder. Throws MissingInput (no folder, no img/, no frames,
/// groundtruth.txt missing when required), MalformedBox / InvalidBox (a bad ground-truth line,
/// named by file and line), and MalformedBox when ground truth and frames differ in number.
SequenceFolder openSequenceFolder(const std::filesystem::path& folder, BoxOrigin origin,
                                  GroundTruth ground_truth = GroundTruth::kRequired);

/// `path` itself if it is a sequence folder, otherwise its subfolders that are (sorted by
/// name). Throws MissingInput if `path` is not a folder or holds no sequence.
std::vector<std::filesystem::path> findSequenceFolders(const std::filesystem::path& path);

/// Decodes one frame as 8-bit grey (1 channel) or BGR (3 channels): grey files stay grey, colour
/// files stay colour. Throws MissingInput if the file is absent, UnreadableFrame if it cannot be
/// decoded.
cv::Mat readFrame(const std::filesystem::path& file);

/// Frames one after the other, from whatever they come from.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Puts the next frame (8-bit grey or BGR) into `frame`; false at the end. Throws
  /// UnreadableFrame for a frame that cannot be decoded or whose size differs from the first.
  virtual bool next(cv::Mat& frame) = 0;
  /// Number of frames, or -1 when unknown in advance (some video containers).
  virtual int frameCount() const = 0;
  /// The file (and, for a video, the frame number) the last frame came from, for messages.
  virtual std::string currentName() const = 0;
};

/// The frames of a sequence folder (or any list of image files), in order.
class ImageFilesSource : public FrameSource {
 public:
  explicit ImageFilesSource(std::vector<std::filesystem::path> files);
  bool next(cv::Mat& frame) override;
  int frameCount() const override { return static_cast<int>(files_.size()); }
  std::string currentName() const override;

 private:
  std::vector<std::filesystem::path> files_;
  size_t next_index_ = 0;
  cv::Size first_size_;
};

/// The frames of a video file (any container OpenCV's FFmpeg backend decodes; the FFmpeg backend
/// only, so that a bad file gets one clear error rather than every backend's complaints).
class VideoFileSource : public FrameSource {
 public:
  /// Throws MissingInput if the file does not exist, UnreadableFrame if it is not a video.
  explicit VideoFileSource(const std::filesystem::path& file);
  ~VideoFileSource() override;
  bool next(cv::Mat& frame) override;
  int frameCount() const override { return frame_count_; }
  std::string currentName() const override;

 private:
  struct Capture;
  std::filesystem::path file_;
  std::unique_ptr<Capture> capture_;
  int frame_count_ = -1;
  int frames_read_ = 0;
  cv::Size first_size_;
};

}  // namespace endoservo::evaluation
