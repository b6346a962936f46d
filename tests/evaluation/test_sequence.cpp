// Sequence folders and videos: listing, decoding, and every bad input named by file (and line).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "endoservo/evaluation/errors.hpp"
#include "endoservo/evaluation/sequence.hpp"
#include "test_support.hpp"

namespace ev = endoservo::evaluation;
namespace fs = std::filesystem;
using ev::testing::messageOf;
using ev::testing::TempFolder;

namespace {

// A small sequence folder: `frames` grey (or colour) PNG frames 64x48, and a ground truth.
fs::path makeSequence(const TempFolder& tmp, const std::string& name, int frames, bool colour,
                      const std::string& ground_truth) {
  const fs::path folder = tmp / name;
  fs::create_directories(folder / "img");
  for (int i = 0; i < frames; ++i) {
    cv::Mat frame(48, 64, colour ? CV_8UC3 : CV_8UC1, cv::Scalar::all(10 * i));
    cv::imwrite((folder / "img" / ("000" + std::to_string(i + 1) + ".png")).string(), frame);
  }
  if (!ground_truth.empty()) tmp.write(name + "/groundtruth.txt", ground_truth);
  return folder;
}

}  // namespace

TEST(Sequence, OpensAFolderWithFramesSortedByName) {
  TempFolder tmp;
  const auto folder = makeSequence(tmp, "seq", 3, false, "1,1,10,10\n2,2,10,10\n3,3,10,10\n");
  tmp.write("seq/img/notes.txt", "not a frame");
  const auto seq = ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased);
  EXPECT_EQ(seq.name, "seq");
  ASSERT_EQ(seq.frame_files.size(), 3u);
  EXPECT_EQ(seq.frame_files[0].filename(), "0001.png");
  EXPECT_EQ(seq.frame_files[2].filename(), "0003.png");
  ASSERT_EQ(seq.ground_truth.size(), 3u);
  EXPECT_DOUBLE_EQ(seq.ground_truth[1].left(), 1.0);
}

TEST(Sequence, MissingFolderImgOrFrames) {
  TempFolder tmp;
  std::string msg = messageOf<ev::MissingInput>(
      [&] { ev::openSequenceFolder(tmp / "absent", ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find((tmp / "absent").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("no such folder"), std::string::npos) << msg;

  fs::create_directories(tmp / "noimg");
  msg = messageOf<ev::MissingInput>([&] { ev::openSequenceFolder(tmp / "noimg", ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find("img"), std::string::npos) << msg;

  fs::create_directories(tmp / "empty/img");
  msg = messageOf<ev::MissingInput>([&] { ev::openSequenceFolder(tmp / "empty", ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find("no frames"), std::string::npos) << msg;
}

TEST(Sequence, GroundTruthRequiredOrOptional) {
  TempFolder tmp;
  const auto folder = makeSequence(tmp, "nogt", 2, false, "");
  const std::string msg =
      messageOf<ev::MissingInput>([&] { ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find("groundtruth.txt"), std::string::npos) << msg;
  const auto seq = ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased, ev::GroundTruth::kOptional);
  EXPECT_TRUE(seq.ground_truth.empty());
  EXPECT_EQ(seq.frame_files.size(), 2u);
}

TEST(Sequence, MalformedGroundTruthNamesTheLine) {
  TempFolder tmp;
  const auto folder = makeSequence(tmp, "bad", 3, false, "1,1,10,10\n2,2,10\n3,3,10,10\n");
  const std::string msg =
      messageOf<ev::MalformedBox>([&] { ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find((folder / "groundtruth.txt").string() + ":2:"), std::string::npos) << msg;
}

TEST(Sequence, ZeroSizeGroundTruthBox) {
  TempFolder tmp;
  const auto folder = makeSequence(tmp, "zero", 2, false, "1,1,10,10\n2,2,0,10\n");
  const std::string msg =
      messageOf<ev::InvalidBox>([&] { ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find("groundtruth.txt:2:"), std::string::npos) << msg;
}

TEST(Sequence, GroundTruthAndFramesMustMatchInNumber) {
  TempFolder tmp;
  const auto folder = makeSequence(tmp, "short", 3, false, "1,1,10,10\n2,2,10,10\n");
  const std::string msg =
      messageOf<ev::MalformedBox>([&] { ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find("2 boxes for 3 frames"), std::string::npos) << msg;
  EXPECT_NE(msg.find("groundtruth.txt:3:"), std::string::npos) << msg;
}

TEST(Sequence, FramesKeepGreyOrColour) {
  TempFolder tmp;
  const auto grey = makeSequence(tmp, "grey", 1, false, "");
  const auto colour = makeSequence(tmp, "colour", 1, true, "");
  EXPECT_EQ(ev::readFrame(grey / "img/0001.png").type(), CV_8UC1);
  EXPECT_EQ(ev::readFrame(colour / "img/0001.png").type(), CV_8UC3);
  // PGM (a fluoroscopy export format) reads as grey.
  const cv::Mat pgm(20, 30, CV_8UC1, cv::Scalar(77));
  cv::imwrite((tmp / "f.pgm").string(), pgm);
  const cv::Mat back = ev::readFrame(tmp / "f.pgm");
  EXPECT_EQ(back.type(), CV_8UC1);
  EXPECT_EQ(back.at<uint8_t>(5, 5), 77);
}

TEST(Sequence, UnreadableFrameIsNamed) {
  TempFolder tmp;
  const auto folder = makeSequence(tmp, "corrupt", 3, false, "");
  tmp.write("corrupt/img/0002.png", "this is not a PNG");
  ev::ImageFilesSource source(ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased,
                                                     ev::GroundTruth::kOptional).frame_files);
  cv::Mat frame;
  ASSERT_TRUE(source.next(frame));
  const std::string msg = messageOf<ev::UnreadableFrame>([&] { source.next(frame); });
  EXPECT_NE(msg.find((folder / "img/0002.png").string()), std::string::npos) << msg;
}

TEST(Sequence, FrameOfAnotherSizeIsRejected) {
  TempFolder tmp;
  const auto folder = makeSequence(tmp, "sizes", 2, false, "");
  cv::imwrite((folder / "img/0002.png").string(), cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)));
  ev::ImageFilesSource source(
      ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased, ev::GroundTruth::kOptional).frame_files);
  cv::Mat frame;
  ASSERT_TRUE(source.next(frame));
  const std::string msg = messageOf<ev::UnreadableFrame>([&] { source.next(frame); });
  EXPECT_NE(msg.find("10x10"), std::string::npos) << msg;
  EXPECT_NE(msg.find("64x48"), std::string::npos) << msg;
}

TEST(Sequence, FindsSequencesInAParentFolder) {
  TempFolder tmp;
  makeSequence(tmp, "b_seq", 1, false, "1,1,2,2\n");
  makeSequence(tmp, "a_seq", 1, false, "1,1,2,2\n");
  fs::create_directories(tmp / "not_a_sequence");
  const auto found = ev::findSequenceFolders(tmp.path());
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].filename(), "a_seq");
  EXPECT_EQ(found[1].filename(), "b_seq");
  EXPECT_EQ(ev::findSequenceFolders(tmp / "a_seq").size(), 1u);
  EXPECT_THROW(ev::findSequenceFolders(tmp / "not_a_sequence"), ev::MissingInput);
  EXPECT_THROW(ev::findSequenceFolders(tmp / "absent"), ev::MissingInput);
}

TEST(Sequence, VideoFileFrames) {
  TempFolder tmp;
  const auto file = tmp / "clip.avi";
  {
    // OpenCV's own MJPEG writer: no codec library needed.
    cv::VideoWriter writer(file.string(), cv::CAP_OPENCV_MJPEG,
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48));
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 5; ++i) writer.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(20 * i, 100, 200)));
  }
  ev::VideoFileSource video(file);
  cv::Mat frame;
  int n = 0;
  while (video.next(frame)) {
    EXPECT_EQ(frame.type(), CV_8UC3);
    EXPECT_EQ(frame.cols, 64);
    ++n;
  }
  EXPECT_EQ(n, 5);
  EXPECT_NE(video.currentName().find("clip.avi"), std::string::npos);
}

TEST(Sequence, MissingOrCorruptVideo) {
  TempFolder tmp;
  EXPECT_THROW(ev::VideoFileSource(tmp / "absent.avi"), ev::MissingInput);
  const auto junk = tmp.write("junk.avi", std::string(4096, 'x'));
  const std::string msg = messageOf<ev::UnreadableFrame>([&] {
    ev::VideoFileSource video(junk);
    cv::Mat frame;
    video.next(frame);
  });
  EXPECT_NE(msg.find("junk.avi"), std::string::npos) << msg;
}
