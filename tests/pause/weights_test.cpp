// Marker weight presets (the names they rest on: tests/motion/body_names_test.cpp).
#include "keypose/pause/weights.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "keypose/error.hpp"
#include "support/test_data.hpp"

namespace keypose::pause {
namespace {

TEST(WeightPresets, UniformAndExtremities) {
  const std::vector<std::string> names = {"vsk:LFHD", "C7",   "LWRA", "RFIN", "LASI", "LKNE",
                                          "LANK",     "RHEE", "RTOE", "T10",  "Head", "Spine"};
  EXPECT_EQ(preset_weights("uniform", names), std::vector<double>(names.size(), 1.0));
  EXPECT_EQ(preset_weights("extremities", names),
            (std::vector<double>{2, 1, 2, 2, 1, 1, 2, 2, 2, 1, 2, 1}));
  EXPECT_THROW(preset_weights("heavy", names), OptionError);
  EXPECT_THROW(preset_weights("extremities", {"C7", "T10", "STRN"}), InputError);
  EXPECT_EQ(weight_presets(), (std::vector<std::string>{"uniform", "extremities"}));
}

// Issue 23, item 11: a weights file saved with a UTF-8 byte-order mark read its first name with
// the mark glued to it.
TEST(WeightsFile, AByteOrderMarkIsSkipped) {
  test::TempDir tmp;
  test::write_text(tmp / "w.txt", "\xEF\xBB\xBFLFHD,3\nC7,0.5\n");
  EXPECT_EQ(read_weights((tmp / "w.txt").string(), {"LFHD", "C7", "T10"}, 1.0), (std::vector<double>{3, 0.5, 1}));
}

}  // namespace
}  // namespace keypose::pause
