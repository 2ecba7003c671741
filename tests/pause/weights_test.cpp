// Marker weight presets (the names they rest on: tests/motion/body_names_test.cpp).
#include "keypose/pause/weights.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "keypose/error.hpp"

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

}  // namespace
}  // namespace keypose::pause
