// Box files: parsing, the 1-based OTB convention, and every malformed line named by file and line.
#include <gtest/gtest.h>

#include <fstream>

#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/evaluation/errors.hpp"
#include "test_support.hpp"

namespace ev = endoservo::evaluation;
using endoservo::tracking::Box;
using ev::testing::messageOf;
using ev::testing::TempFolder;


TEST(BoxIo, OneBasedOtbBoxBecomesZeroBasedCorner) {
  // OTB crossing's first box: the left-most pixel column 205 (1-based) is column 204 (0-based).
  const Box b = ev::parseBoxLine("205.00,151.00,17.00,50.00", ev::BoxOrigin::kOneBased, "gt", 1);
  EXPECT_DOUBLE_EQ(b.left(), 204.0);
  EXPECT_DOUBLE_EQ(b.top(), 150.0);
  EXPECT_DOUBLE_EQ(b.width, 17.0);
  EXPECT_DOUBLE_EQ(b.height, 50.0);
  EXPECT_DOUBLE_EQ(b.cx, 204.0 + 8.5);
  const Box z = ev::parseBoxLine("205,151,17,50", ev::BoxOrigin::kZeroBased, "gt", 1);
  EXPECT_DOUBLE_EQ(z.left(), 205.0);
}

TEST(BoxIo, AcceptsCommasSpacesAndTabs) {
  for (const char* text : {"1,2,3,4", "1 2 3 4", "1, 2, 3, 4", "1\t2\t3\t4", "  1,2,3,4  ",
                           "1,2,3,4,", "1.5e0,2,3,4"}) {
    const Box b = ev::parseBoxLine(text, ev::BoxOrigin::kZeroBased, "f", 1);
    EXPECT_DOUBLE_EQ(b.width, 3.0) << text;
    EXPECT_DOUBLE_EQ(b.height, 4.0) << text;
  }
}

TEST(BoxIo, MalformedLinesNameFileAndLine) {
  for (const char* text : {"1,2,3", "", "1,,2,3,4", "a,b,c,d", "1,2,3,4,5", "1,2,3,4x",
                           "nan,1,2,3", "1,inf,2,3", "1;2;3;4"}) {
    const std::string msg = messageOf<ev::MalformedBox>(
        [&] { ev::parseBoxLine(text, ev::BoxOrigin::kOneBased, "seq/groundtruth.txt", 7); });
    EXPECT_NE(msg.find("seq/groundtruth.txt:7:"), std::string::npos) << text << " -> " << msg;
  }
}

TEST(BoxIo, ZeroOrNegativeSizeIsAnInvalidBox) {
  for (const char* text : {"1,2,0,4", "1,2,3,0", "1,2,-3,4", "0,0,0,0"}) {
    const std::string msg = messageOf<ev::InvalidBox>(
        [&] { ev::parseBoxLine(text, ev::BoxOrigin::kOneBased, "gt.txt", 3); });
    EXPECT_NE(msg.find("gt.txt:3:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("size"), std::string::npos) << msg;
  }
}

TEST(BoxIo, ReadFileReportsTheBadLine) {
  TempFolder tmp;
  const auto file = tmp.write("gt.txt", "1,1,10,10\n2,2,10,10\n3,3,ten,10\n4,4,10,10\n");
  const std::string msg =
      messageOf<ev::MalformedBox>([&] { ev::readBoxFile(file.string(), ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find(file.string() + ":3:"), std::string::npos) << msg;
}

TEST(BoxIo, BlankLinesOnlyAtTheEndAndWindowsLineEnds) {
  TempFolder tmp;
  const auto good = tmp.write("good.txt", "1,1,10,10\r\n2,2,10,10\r\n\n\n");
  EXPECT_EQ(ev::readBoxFile(good.string(), ev::BoxOrigin::kOneBased).size(), 2u);
  const auto gap = tmp.write("gap.txt", "1,1,10,10\n\n2,2,10,10\n");
  const std::string msg =
      messageOf<ev::MalformedBox>([&] { ev::readBoxFile(gap.string(), ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find(gap.string() + ":2:"), std::string::npos) << msg;
  const auto empty = tmp.write("empty.txt", "\n");
  EXPECT_THROW(ev::readBoxFile(empty.string(), ev::BoxOrigin::kOneBased), ev::MalformedBox);
}

TEST(BoxIo, MissingFile) {
  TempFolder tmp;
  const auto file = tmp / "nothing.txt";
  const std::string msg =
      messageOf<ev::MissingInput>([&] { ev::readBoxFile(file.string(), ev::BoxOrigin::kOneBased); });
  EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
}

TEST(BoxIo, WriteAndReadBackInTheFileConvention) {
  TempFolder tmp;
  const std::vector<Box> boxes = {Box::fromCorner(204, 150, 17, 50), Box::fromCorner(0.25, 1.5, 3, 4)};
  const auto file = tmp / "out.txt";
  ev::writeBoxFile(file.string(), boxes, ev::BoxOrigin::kOneBased);
  std::ifstream in(file);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "205.00,151.00,17.00,50.00");
  const auto back = ev::readBoxFile(file.string(), ev::BoxOrigin::kOneBased);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_DOUBLE_EQ(back[1].left(), 0.25);
  EXPECT_DOUBLE_EQ(back[1].top(), 1.5);
  EXPECT_EQ(ev::formatBoxLine(boxes[0], ev::BoxOrigin::kZeroBased), "204.00,150.00,17.00,50.00");
  EXPECT_THROW(ev::writeBoxFile((tmp / "no/such/dir/out.txt").string(), boxes, ev::BoxOrigin::kOneBased),
               ev::WriteError);
}

TEST(BoxIo, InsideAndOverlapChecks) {
  // 100 x 80 image.
  EXPECT_NO_THROW(ev::checkBoxInsideImage(Box::fromCorner(0, 0, 100, 80), 100, 80, "f", 1));
  EXPECT_NO_THROW(ev::checkBoxInsideImage(Box::fromCorner(-0.4, 0, 10, 10), 100, 80, "f", 1));
  const std::string msg = messageOf<ev::InvalidBox>(
      [&] { ev::checkBoxInsideImage(Box::fromCorner(95, 10, 10, 10), 100, 80, "gt.txt", 1); });
  EXPECT_NE(msg.find("gt.txt:1:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("100x80"), std::string::npos) << msg;
  EXPECT_THROW(ev::checkBoxInsideImage(Box::fromCorner(10, -3, 10, 10), 100, 80, "f", 1), ev::InvalidBox);
  // Partly outside is fine for later frames; wholly outside is not.
  EXPECT_NO_THROW(ev::checkBoxOverlapsImage(Box::fromCorner(95, 10, 10, 10), 100, 80, "f", 2));
  EXPECT_THROW(ev::checkBoxOverlapsImage(Box::fromCorner(100, 10, 10, 10), 100, 80, "f", 2), ev::InvalidBox);
  EXPECT_THROW(ev::checkBoxOverlapsImage(Box::fromCorner(-20, -20, 10, 10), 100, 80, "f", 2), ev::InvalidBox);
}
