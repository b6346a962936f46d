// The planner's errors and its parts on drawn images.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "roadmap_test_support.hpp"

namespace endoservo::roadmap::test {
namespace {

TEST(Planner, Placeholder) { SUCCEED(); }

}  // namespace
}  // namespace endoservo::roadmap::test
