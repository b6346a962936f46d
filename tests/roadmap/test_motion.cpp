#include <gtest/gtest.h>

#include "endoservo/roadmap/motion.hpp"

TEST(Motion, Placeholder) { SUCCEED(); }
