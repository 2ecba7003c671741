// Body parts by point name: the extremities (weight presets, the up-axis head/feet cue) and the
// normal form the pelvis and hip patterns are matched in.
#include "motion/body_names_internal.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace keypose::motion::detail {
namespace {

TEST(PrepareBodyNames, NamesOfCommonMarkerSetsAndSkeletons) {
  const struct {
    const char* name;
    BodyPart part;
  } cases[] = {
      // Vicon Plug-in Gait, CMU markers.
      {"LFHD", BodyPart::head}, {"RBHD", BodyPart::head}, {"LWRA", BodyPart::hand}, {"RWRB", BodyPart::hand},
      {"LFIN", BodyPart::hand}, {"LANK", BodyPart::foot}, {"RHEE", BodyPart::foot}, {"LTOE", BodyPart::foot},
      {"LKNE", BodyPart::other}, {"LELB", BodyPart::other}, {"CLAV", BodyPart::other},
      // OpenSim: the thigh's "Rear" is not an ear, the shank is no ankle.
      {"Top.Head", BodyPart::head}, {"R.Heel", BodyPart::foot}, {"L.Toe.Tip", BodyPart::foot},
      {"R.Midfoot.Sup", BodyPart::foot}, {"R.Thigh.Rear", BodyPart::other}, {"R.Shank.Upper", BodyPart::other},
      // BVH, ASF, OpenPose / Pose2Sim, the dance folder.
      {"LeftHand", BodyPart::hand}, {"LeftHandIndex1", BodyPart::hand}, {"RightFoot", BodyPart::foot},
      {"LeftToeBase", BodyPart::foot}, {"LeftForeArm", BodyPart::other}, {"Head_end", BodyPart::head},
      {"lhand", BodyPart::hand}, {"rfingers", BodyPart::hand}, {"lthumb", BodyPart::hand}, {"ltoes", BodyPart::foot},
      {"rfoot", BodyPart::foot}, {"upperneck", BodyPart::other}, {"RBigToe", BodyPart::foot},
      {"LSmallToe", BodyPart::foot}, {"Nose", BodyPart::head}, {"LEar", BodyPart::head}, {"REye", BodyPart::head},
      {"RWrist", BodyPart::hand}, {"left_wrist", BodyPart::hand}, {"right_heel", BodyPart::foot},
      {"left_head", BodyPart::head}, {"left_forearm", BodyPart::other}, {"mixamorig:LeftHand", BodyPart::hand},
  };
  for (const auto& c : cases) EXPECT_EQ(body_part(c.name), c.part) << c.name;
}

TEST(PrepareBodyNames, WordsAndNormalForm) {
  EXPECT_EQ(name_words("RBigToe"), (std::vector<std::string>{"r", "big", "toe"}));
  EXPECT_EQ(name_words("LeftHandIndex1"), (std::vector<std::string>{"left", "hand", "index1"}));
  EXPECT_EQ(name_words("vsk:LFHD"), (std::vector<std::string>{"lfhd"}));
  EXPECT_EQ(name_words("R.Thigh.Rear"), (std::vector<std::string>{"r", "thigh", "rear"}));
  EXPECT_EQ(normalize_name("vskvsk:L.ASIS"), "lasis");
  EXPECT_EQ(normalize_name("left_waist"), "leftwaist");
}

}  // namespace
}  // namespace keypose::motion::detail
