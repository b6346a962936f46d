// dicom::CineReader on files written here with GDCM: frames, grey mappings, frame time and
// pixel spacing from each combination of tags, and every kind of bad file with its error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "dicom_test_files.hpp"
#include "endoservo/dicom/cine_reader.hpp"
#include "test_support.hpp"  // tests/evaluation: messageOf

namespace fs = std::filesystem;
using endoservo::dicom::CineReader;
using endoservo::dicom::SpacingSource;
using endoservo::dicom::testing::CineFile;
using endoservo::dicom::testing::movingSquare8;
using endoservo::dicom::testing::writeCine;
namespace dicom = endoservo::dicom;
using endoservo::evaluation::testing::messageOf;

namespace {

class CineReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() /
              ("endoservo-dicom-" + std::to_string(::getpid()) + "-" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(folder_);
    fs::create_directories(folder_);
  }
  void TearDown() override { fs::remove_all(folder_); }
  fs::path write(const CineFile& cine, const std::string& name = "run.dcm") {
    const fs::path file = folder_ / name;
    writeCine(file, cine);
    return file;
  }
  CineFile eightBit(int frames = 5) {
    CineFile cine;
    cine.frames = movingSquare8(frames, {16, 12});
    return cine;
  }
  fs::path folder_;
};

// One 16-bit frame holding the given values in its first pixels (the rest 0).
cv::Mat sixteenBit(const std::vector<uint16_t>& values) {
  cv::Mat f(2, 4, CV_16UC1, cv::Scalar(0));
  for (size_t i = 0; i < values.size(); ++i) f.at<uint16_t>(static_cast<int>(i / 4), static_cast<int>(i % 4)) = values[i];
  return f;
}

}  // namespace

TEST_F(CineReaderTest, MultiFrameEightBitFramesComeBackAsWritten) {
  const CineFile cine = eightBit(5);
  const CineReader reader(write(cine));
  EXPECT_EQ(reader.frameCount(), 5);
  EXPECT_EQ(reader.info().modality, "XA");
  EXPECT_EQ(reader.info().rows, 12);
  EXPECT_EQ(reader.info().columns, 16);
  for (int i = 0; i < 5; ++i) {
    const cv::Mat f = reader.frame(i);
    ASSERT_EQ(f.type(), CV_8UC1);
    EXPECT_EQ(cv::norm(f, cine.frames[static_cast<size_t>(i)], cv::NORM_INF), 0.0) << "frame " << i;
  }
  EXPECT_THROW(reader.frame(5), std::out_of_range);
  EXPECT_DOUBLE_EQ(reader.info().frame_time_ms, 66.667);
  EXPECT_NE(reader.info().frame_time_source.find("FrameTime (0018,1063)"), std::string::npos);
}

TEST_F(CineReaderTest, ImplicitLittleEndianReadsTheSame) {
  CineFile cine = eightBit(3);
  cine.transfer_syntax_uid = "1.2.840.10008.1.2";
  const CineReader reader(write(cine));
  EXPECT_EQ(reader.info().transfer_syntax_uid, "1.2.840.10008.1.2");
  EXPECT_EQ(cv::norm(reader.frame(2), cine.frames[2], cv::NORM_INF), 0.0);
}

TEST_F(CineReaderTest, SixteenBitWithoutWindowSpansTheRunsRange) {
  CineFile cine;
  cine.frames = {sixteenBit({1000, 2000, 3000}), sixteenBit({1000, 1500, 3000})};
  cine.bits_stored = 12;
  const CineReader reader(write(cine));
  // 0 occurs too (the rest of each frame), so the range is 0..3000.
  const cv::Mat f = reader.frame(0);
  EXPECT_EQ(f.at<uint8_t>(0, 0), 85);   // 1000 / 3000 * 255
  EXPECT_EQ(f.at<uint8_t>(0, 2), 255);
  EXPECT_EQ(f.at<uint8_t>(1, 0), 0);
  EXPECT_NE(reader.info().grey_mapping.find("0..3000"), std::string::npos) << reader.info().grey_mapping;
}

TEST_F(CineReaderTest, WindowAndRescaleFollowTheLinearVoiFunction) {
  CineFile cine;
  cine.frames = {sixteenBit({100, 200, 300, 150})};
  // v = 2 * stored - 100: 100, 300, 500, 200; window 300 +- 100.
  cine.tags = {{0x0018, 0x1063, "DS", "40"}, {0x0028, 0x1053, "DS", "2"}, {0x0028, 0x1052, "DS", "-100"},
               {0x0028, 0x1050, "DS", "300"}, {0x0028, 0x1051, "DS", "201"}};
  const CineReader reader(write(cine));
  const cv::Mat f = reader.frame(0);
  EXPECT_EQ(f.at<uint8_t>(0, 0), 0);    // below the window
  EXPECT_EQ(f.at<uint8_t>(0, 1), 128);  // ((300 - 299.5) / 200 + 0.5) * 255 = 128.1
  EXPECT_EQ(f.at<uint8_t>(0, 2), 255);  // above
  EXPECT_EQ(f.at<uint8_t>(0, 3), 1);    // ((200 - 299.5) / 200 + 0.5) * 255 = 0.64
}

TEST_F(CineReaderTest, MonochromeOneIsInverted) {
  CineFile cine = eightBit(1);
  cine.photometric = "MONOCHROME1";
  const CineReader reader(write(cine));
  cv::Mat expected;
  cv::bitwise_not(cine.frames[0], expected);
  EXPECT_EQ(cv::norm(reader.frame(0), expected, cv::NORM_INF), 0.0);
}

TEST_F(CineReaderTest, SpacingIsCorrectedByTheMagnificationFactor) {
  CineFile cine = eightBit(2);
  cine.tags.push_back({0x0018, 0x1164, "DS", "0.3\\0.3"});
  cine.tags.push_back({0x0018, 0x1114, "DS", "1.5"});
  cine.tags.push_back({0x0018, 0x1110, "DS", "1000"});  // ignored: the factor wins
  cine.tags.push_back({0x0018, 0x1111, "DS", "800"});
  cine.tags.push_back({0x0028, 0x0030, "DS", "0.9\\0.9"});
  const CineReader reader(write(cine));
  EXPECT_NEAR(reader.info().pixel_spacing_mm, 0.2, 1e-12);
  EXPECT_EQ(reader.info().spacing_source, SpacingSource::kImagerCorrectedByFactor);
  EXPECT_NE(reader.info().spacing_text.find("(0018,1114)"), std::string::npos);
}

TEST_F(CineReaderTest, SpacingIsCorrectedByTheDistances) {
  CineFile cine = eightBit(2);
  cine.tags.push_back({0x0018, 0x1164, "DS", "0.3\\0.3"});
  cine.tags.push_back({0x0018, 0x1110, "DS", "1000"});
  cine.tags.push_back({0x0018, 0x1111, "DS", "750"});
  const CineReader reader(write(cine));
  EXPECT_NEAR(reader.info().pixel_spacing_mm, 0.225, 1e-12);
  EXPECT_EQ(reader.info().spacing_source, SpacingSource::kImagerCorrectedByDistances);
}

TEST_F(CineReaderTest, SpacingFallsBackToImagerThenPixelSpacingThenUnknown) {
  CineFile imager = eightBit(2);
  imager.tags.push_back({0x0018, 0x1164, "DS", "0.3\\0.3"});
  const CineReader a(write(imager, "a.dcm"));
  EXPECT_DOUBLE_EQ(a.info().pixel_spacing_mm, 0.3);
  EXPECT_EQ(a.info().spacing_source, SpacingSource::kImagerUncorrected);

  CineFile pixel = eightBit(2);
  pixel.tags.push_back({0x0028, 0x0030, "DS", "0.25\\0.25"});
  const CineReader b(write(pixel, "b.dcm"));
  EXPECT_DOUBLE_EQ(b.info().pixel_spacing_mm, 0.25);
  EXPECT_EQ(b.info().spacing_source, SpacingSource::kPixelSpacing);

  const CineReader c(write(eightBit(2), "c.dcm"));
  EXPECT_EQ(c.info().pixel_spacing_mm, 0.0);
  EXPECT_EQ(c.info().spacing_source, SpacingSource::kNone);

  CineFile skewed = eightBit(2);
  skewed.tags.push_back({0x0018, 0x1164, "DS", "0.3\\0.4"});
  const CineReader d(write(skewed, "d.dcm"));
  EXPECT_EQ(d.info().pixel_spacing_mm, 0.0);
  EXPECT_NE(d.info().spacing_text.find("not square"), std::string::npos) << d.info().spacing_text;
}

TEST_F(CineReaderTest, FrameTimeFromVectorOrRates) {
  CineFile vec = eightBit(3);
  vec.tags = {{0x0018, 0x1065, "DS", "0\\40\\60"}};
  EXPECT_DOUBLE_EQ(CineReader(write(vec, "v.dcm")).info().frame_time_ms, 50.0);
  CineFile cine_rate = eightBit(3);
  cine_rate.tags = {{0x0018, 0x0040, "IS", "25"}};
  EXPECT_DOUBLE_EQ(CineReader(write(cine_rate, "r.dcm")).info().frame_time_ms, 40.0);
  CineFile display = eightBit(3);
  display.tags = {{0x0008, 0x2144, "IS", "10"}};
  EXPECT_DOUBLE_EQ(CineReader(write(display, "d.dcm")).info().frame_time_ms, 100.0);
  CineFile none = eightBit(3);
  none.tags = {};
  const CineReader untimed(write(none, "n.dcm"));
  EXPECT_EQ(untimed.info().frame_time_ms, 0.0);
  EXPECT_EQ(untimed.info().frame_time_source, "");
}

TEST_F(CineReaderTest, CompressedTransferSyntaxIsRefusedByUid) {
  CineFile cine = eightBit(2);
  cine.transfer_syntax_uid = "1.2.840.10008.1.2.4.50";  // JPEG baseline
  cine.encapsulated = true;
  const fs::path file = write(cine);
  const std::string what = messageOf<dicom::UnsupportedTransferSyntax>([&] { CineReader r(file); });
  EXPECT_NE(what.find(file.string()), std::string::npos) << what;
  EXPECT_NE(what.find("1.2.840.10008.1.2.4.50"), std::string::npos) << what;
  EXPECT_NE(what.find("compressed"), std::string::npos) << what;
}

TEST_F(CineReaderTest, WrongModalityIsNamed) {
  CineFile cine = eightBit(2);
  cine.modality = "CT";
  const fs::path file = write(cine);
  const std::string what = messageOf<dicom::WrongModality>([&] { CineReader r(file); });
  EXPECT_NE(what.find("modality is CT"), std::string::npos) << what;
  EXPECT_NE(what.find(file.string()), std::string::npos) << what;
  CineFile rf = eightBit(2);
  rf.modality = "RF";
  EXPECT_EQ(CineReader(write(rf, "rf.dcm")).info().modality, "RF");
}

TEST_F(CineReaderTest, MoreFramesAnnouncedThanHeldIsAMismatch) {
  CineFile cine = eightBit(4);
  cine.number_of_frames = 6;
  const fs::path file = write(cine);
  const std::string what = messageOf<dicom::FrameCountMismatch>([&] { CineReader r(file); });
  EXPECT_NE(what.find("NumberOfFrames (0028,0008) is 6"), std::string::npos) << what;
  EXPECT_NE(what.find("(4 frames)"), std::string::npos) << what;
  CineFile fewer = eightBit(4);
  fewer.number_of_frames = 3;
  EXPECT_THROW(CineReader(write(fewer, "fewer.dcm")), dicom::FrameCountMismatch);
}

TEST_F(CineReaderTest, TruncatedFileIsAnErrorNamingIt) {
  const fs::path file = write(eightBit(4));
  endoservo::dicom::testing::truncate(file, fs::file_size(file) - 300);
  const std::string what = messageOf<dicom::DicomError>([&] { CineReader r(file); });
  EXPECT_NE(what.find(file.string()), std::string::npos) << what;
  endoservo::dicom::testing::truncate(file, 100);  // inside the preamble
  EXPECT_THROW(CineReader r(file), dicom::NotDicom);
}

TEST_F(CineReaderTest, NotDicomAtAllOrNoFile) {
  const fs::path text = folder_ / "notes.dcm";
  std::ofstream(text) << "this is not a DICOM file\n";
  const std::string what = messageOf<dicom::NotDicom>([&] { CineReader r(text); });
  EXPECT_NE(what.find(text.string()), std::string::npos) << what;
  EXPECT_FALSE(dicom::looksLikeDicom(text));
  EXPECT_THROW(CineReader(folder_ / "absent.dcm"), dicom::NotDicom);
}

// Debian's GDCM aborts (an assertion) on a file meta group whose length runs past the file; the
// reader parses in a child process first, so this is an error, not a crash.
TEST_F(CineReaderTest, AFileGdcmAbortsOnIsAnErrorNotACrash) {
  const fs::path file = write(eightBit(2));
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(139);  // the high byte of (0002,0000) FileMetaInformationGroupLength's length
  f.put(static_cast<char>(0x49));
  f.close();
  const std::string what = messageOf<dicom::NotDicom>([&] { CineReader r(file); });
  EXPECT_NE(what.find(file.string()), std::string::npos) << what;
  EXPECT_NE(what.find("GDCM's parser aborts"), std::string::npos) << what;
}

TEST_F(CineReaderTest, MissingAndInvalidTagsAreNamed) {
  CineFile no_rows = eightBit(2);
  no_rows.leave_out_rows = true;
  EXPECT_NE(messageOf<dicom::MissingTag>([&] { CineReader r(write(no_rows, "a.dcm")); }).find("Rows (0028,0010)"),
            std::string::npos);
  CineFile no_modality = eightBit(2);
  no_modality.modality = "";
  EXPECT_NE(messageOf<dicom::MissingTag>([&] { CineReader r(write(no_modality, "b.dcm")); }).find("Modality (0008,0060)"),
            std::string::npos);
  CineFile twelve = eightBit(2);
  twelve.bits_allocated_override = 12;
  EXPECT_NE(messageOf<dicom::InvalidTag>([&] { CineReader r(write(twelve, "c.dcm")); }).find("BitsAllocated (0028,0100) is 12"),
            std::string::npos);
  CineFile colour = eightBit(2);
  colour.photometric = "RGB";
  EXPECT_THROW(CineReader(write(colour, "d.dcm")), dicom::InvalidTag);
  CineFile bad_time = eightBit(2);
  bad_time.tags = {{0x0018, 0x1063, "DS", "fast"}};
  EXPECT_NE(messageOf<dicom::InvalidTag>([&] { CineReader r(write(bad_time, "e.dcm")); }).find("FrameTime (0018,1063)"),
            std::string::npos);
}

TEST_F(CineReaderTest, LooksLikeDicomByItsPreamble) {
  EXPECT_TRUE(dicom::looksLikeDicom(write(eightBit(1))));
  EXPECT_FALSE(dicom::looksLikeDicom(folder_ / "absent.dcm"));
}
