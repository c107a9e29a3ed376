// The figure smoothctl report draws (client/formats/figure.h): its nodes, parents, offsets and
// operations from BVH and ASF/AMC text written here, the ASF geometry the reader now keeps,
// and a C3D's or TRC's markers. The page's forward kinematics over these is checked against
// scipy in tests/cli/report_test.py.
#include "client/formats/figure.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "client/formats/asf_skeleton.h"
#include "client/formats/mocap_clip.h"
#include "gtest/gtest.h"
#include "tests/client/format_test_util.h"

namespace smoothd::client {
namespace {

using ::smoothd::testing::ScratchDir;
using ::smoothd::testing::ValueOrFail;

constexpr double kDegree = std::numbers::pi / 180.0;

constexpr char kBvh[] =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 1 2 3\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Chest\n"
    "  {\n"
    "    OFFSET 0 5 0\n"
    "    CHANNELS 3 Yrotation Xrotation Zrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 2.5 0\n"
    "    }\n"
    "  }\n"
    "  JOINT Leg\n"
    "  {\n"
    "    OFFSET 1 -4 0\n"
    "    CHANNELS 1 Xrotation\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 1\n"
    "Frame Time: 0.0083333\n"
    "0 0 0 10 20 30 1 2 3 4\n";

TEST(FigureTest, BvhJointsAndEndSitesWithTheirOffsetsAndChannelsInOrder) {
  ScratchDir dir;
  const MocapClip clip = ValueOrFail(ReadClip(dir.Write("a.bvh", kBvh)));
  const Figure figure = ValueOrFail(FigureOf(clip));
  EXPECT_EQ(figure.kind, Figure::Kind::kSkeleton);
  EXPECT_FALSE(figure.offset_in_own_frame);  // A BVH OFFSET is in the parent's frame.
  EXPECT_EQ(figure.up_axis, 1);
  ASSERT_EQ(figure.nodes.size(), 4u);
  EXPECT_EQ(figure.nodes[0].name, "Hips");
  EXPECT_EQ(figure.nodes[0].parent, -1);
  EXPECT_EQ(figure.nodes[0].offset, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(figure.nodes[1].name, "Chest");
  EXPECT_EQ(figure.nodes[1].parent, 0);
  EXPECT_EQ(figure.nodes[2].name, "Chest.end");
  EXPECT_EQ(figure.nodes[2].parent, 1);
  EXPECT_EQ(figure.nodes[2].offset, (std::array<double, 3>{0, 2.5, 0}));
  EXPECT_TRUE(figure.nodes[2].rotations.empty());
  EXPECT_EQ(figure.nodes[3].name, "Leg");
  EXPECT_EQ(figure.nodes[3].parent, 0);  // After the End Site's and Chest's braces close.
  // Hips: translations X, Y, Z (channels 0-2), rotations in the CHANNELS order Z, X, Y.
  ASSERT_EQ(figure.nodes[0].translations.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(figure.nodes[0].translations[k].channel, k);
    EXPECT_EQ(figure.nodes[0].translations[k].axis, k);
    EXPECT_EQ(figure.nodes[0].translations[k].scale, 1.0);
  }
  ASSERT_EQ(figure.nodes[0].rotations.size(), 3u);
  const int hips_axes[3] = {2, 0, 1};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(figure.nodes[0].rotations[k].channel, 3 + k);
    EXPECT_EQ(figure.nodes[0].rotations[k].axis, hips_axes[k]);
    EXPECT_DOUBLE_EQ(figure.nodes[0].rotations[k].scale, kDegree);
  }
  const int chest_axes[3] = {1, 0, 2};
  ASSERT_EQ(figure.nodes[1].rotations.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(figure.nodes[1].rotations[k].channel, 6 + k);
    EXPECT_EQ(figure.nodes[1].rotations[k].axis, chest_axes[k]);
  }
  ASSERT_EQ(figure.nodes[3].rotations.size(), 1u);
  EXPECT_EQ(figure.nodes[3].rotations[0].channel, 9);
  EXPECT_EQ(figure.nodes[3].rotations[0].axis, 0);
}

TEST(FigureTest, BvhHierarchyIsTheReadersWhereverItsLinesBreak) {
  // The reader's tokens may share lines ("JOINT Chest { OFFSET ..."): the same figure.
  ScratchDir dir;
  const MocapClip apart = ValueOrFail(ReadClip(dir.Write("a.bvh", kBvh)));
  std::string text = kBvh;
  const size_t motion = text.find("MOTION");
  std::string head = text.substr(0, motion);
  std::replace(head.begin(), head.end(), '\n', ' ');
  const MocapClip together =
      ValueOrFail(ReadClip(dir.Write("b.bvh", "HIERARCHY\n" + head.substr(10) + "\n" +
                                                  text.substr(motion))));
  const Figure a = ValueOrFail(FigureOf(apart)), b = ValueOrFail(FigureOf(together));
  ASSERT_EQ(b.nodes.size(), a.nodes.size());
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    EXPECT_EQ(b.nodes[i].name, a.nodes[i].name);
    EXPECT_EQ(b.nodes[i].parent, a.nodes[i].parent);
    EXPECT_EQ(b.nodes[i].offset, a.nodes[i].offset);
    EXPECT_EQ(b.nodes[i].rotations.size(), a.nodes[i].rotations.size());
    EXPECT_EQ(b.nodes[i].translations.size(), a.nodes[i].translations.size());
  }
}

// A root, a bone along -y of length 2 with its axis turned 90 degrees about z, and a child.
constexpr char kAsf[] =
    ":version 1.10\n"
    ":units\n"
    "  length 0.45\n"
    "  angle deg\n"
    ":root\n"
    "   order TX TY TZ RX RY RZ\n"
    "   axis XYZ\n"
    "   position 0 1 0\n"
    "   orientation 0 0 0\n"
    ":bonedata\n"
    "  begin\n"
    "     name thigh\n"
    "     direction 0 -1 0\n"
    "     length 2\n"
    "     axis 0 0 90 XYZ\n"
    "     dof rx rz\n"
    "  end\n"
    "  begin\n"
    "     name shin\n"
    "     direction 0 0 1\n"
    "     length 3\n"
    "     axis 0 0 0 XYZ\n"
    "     dof rx ry rz\n"
    "  end\n"
    ":hierarchy\n"
    "  begin\n"
    "    root thigh\n"
    "    thigh shin\n"
    "  end\n";

constexpr char kAmc[] =
    ":FULLY-SPECIFIED\n"
    ":DEGREES\n"
    "1\n"
    "root 1 2 3 4 5 6\n"
    "thigh 10 20\n"
    "shin 1 2 3\n";

TEST(FigureTest, AsfKeepsDirectionLengthAxisAndHierarchy) {
  ScratchDir dir;
  const AsfSkeleton skeleton = ValueOrFail(ReadAsf(dir.Write("s.asf", kAsf)));
  ASSERT_EQ(skeleton.segments.size(), 3u);
  EXPECT_EQ(skeleton.root_position, (std::array<double, 3>{0, 1, 0}));
  const AsfSegment& thigh = *skeleton.Find("thigh");
  EXPECT_EQ(thigh.parent, "root");
  EXPECT_EQ(thigh.direction, (std::array<double, 3>{0, -1, 0}));
  EXPECT_EQ(thigh.length, 2.0);
  EXPECT_EQ(thigh.axis, (std::array<double, 3>{0, 0, 90}));
  EXPECT_EQ(thigh.axis_order, "XYZ");
  EXPECT_EQ(skeleton.Find("shin")->parent, "thigh");
  EXPECT_EQ(skeleton.Find("root")->parent, "");
}

TEST(FigureTest, AmcBonesEndAtLengthTimesDirectionTurnedByTheirAxis) {
  ScratchDir dir;
  dir.Write("s.asf", kAsf);
  const MocapClip clip = ValueOrFail(ReadClip(dir.Write("s.amc", kAmc), {.asf_path = dir.File("s.asf")}));
  const Figure figure = ValueOrFail(FigureOf(clip));
  EXPECT_EQ(figure.kind, Figure::Kind::kSkeleton);
  EXPECT_TRUE(figure.offset_in_own_frame);
  ASSERT_EQ(figure.nodes.size(), 3u);
  EXPECT_EQ(figure.nodes[0].name, "root");
  EXPECT_EQ(figure.nodes[0].offset, (std::array<double, 3>{0, 1, 0}));  // ":root position".
  EXPECT_EQ(figure.nodes[1].name, "thigh");
  EXPECT_EQ(figure.nodes[1].parent, 0);
  EXPECT_EQ(figure.nodes[1].offset, (std::array<double, 3>{0, -2, 0}));
  EXPECT_EQ(figure.nodes[2].parent, 1);
  EXPECT_EQ(figure.nodes[2].offset, (std::array<double, 3>{0, 0, 3}));
  // C = Rz(90 degrees) (rows: x -> y), C^-1 its transpose.
  const std::array<double, 9> c = figure.nodes[1].pre;
  const double expected[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  for (int k = 0; k < 9; ++k) {
    EXPECT_NEAR(c[k], expected[k], 1e-15) << k;
    EXPECT_NEAR(figure.nodes[1].post[k], expected[3 * (k % 3) + k / 3], 1e-15) << k;
  }
  // Extrinsic dofs "rx rz": R = Rz Rx, so the operations (applied left to right) are z, then x.
  ASSERT_EQ(figure.nodes[1].rotations.size(), 2u);
  EXPECT_EQ(figure.nodes[1].rotations[0].axis, 2);
  EXPECT_EQ(clip.channels[figure.nodes[1].rotations[0].channel].name, "thigh.rz");
  EXPECT_EQ(figure.nodes[1].rotations[1].axis, 0);
  EXPECT_EQ(clip.channels[figure.nodes[1].rotations[1].channel].name, "thigh.rx");
  // The root: TX TY TZ as translations, RX RY RZ as z, y, x.
  ASSERT_EQ(figure.nodes[0].translations.size(), 3u);
  EXPECT_EQ(clip.channels[figure.nodes[0].translations[0].channel].name, "root.TX");
  ASSERT_EQ(figure.nodes[0].rotations.size(), 3u);
  EXPECT_EQ(clip.channels[figure.nodes[0].rotations[0].channel].name, "root.RZ");
  EXPECT_EQ(clip.channels[figure.nodes[0].rotations[2].channel].name, "root.RX");
}

TEST(FigureTest, AsfHierarchyErrorsNameTheSegment) {
  ScratchDir dir;
  std::string unknown = kAsf;
  unknown.replace(unknown.find("thigh shin"), 10, "thigh calf");
  EXPECT_EQ(smoothd::testing::InvalidArgumentMessage(ReadAsf(dir.Write("u.asf", unknown))),
            absl::StrCat(dir.File("u.asf"), ":28: hierarchy: 'calf' is not a bone of the skeleton"));
  std::string twice = kAsf;
  twice.replace(twice.find("thigh shin"), 10, "thigh shin\n    root shin");
  EXPECT_EQ(smoothd::testing::InvalidArgumentMessage(ReadAsf(dir.Write("t.asf", twice))),
            absl::StrCat(dir.File("t.asf"),
                         ":29: hierarchy: 'shin' already has the parent 'thigh'"));
  // A cycle (thigh under shin under thigh) reads, but cannot be drawn.
  std::string cycle = kAsf;
  cycle.replace(cycle.find("root thigh"), 10, "shin thigh");
  dir.Write("c.asf", cycle);
  const MocapClip clip =
      ValueOrFail(ReadClip(dir.Write("c.amc", kAmc), {.asf_path = dir.File("c.asf")}));
  EXPECT_EQ(smoothd::testing::InvalidArgumentMessage(FigureOf(clip)),
            absl::StrCat(dir.File("c.asf"),
                         ": hierarchy: segment 'thigh' is its own ancestor (the :hierarchy "
                         "section has a cycle): the skeleton cannot be drawn"));
  std::string axis = kAsf;
  axis.replace(axis.find("axis 0 0 90 XYZ"), 15, "axis 0 0 90 XXY");
  EXPECT_EQ(smoothd::testing::InvalidArgumentMessage(ReadAsf(dir.Write("a.asf", axis))),
            absl::StrCat(dir.File("a.asf"),
                         ":15: expected 'axis A B C ORDER' (ORDER of X, Y and Z)"));
}

TEST(FigureTest, MarkersAreTheirThreePositionChannels) {
  ScratchDir dir;
  const std::string csv = dir.Write("m.csv", "time,A.X,A.Y,A.Z,B.X,B.Y,other\n0,1,2,3,4,5,6\n");
  MocapClip clip = ValueOrFail(ReadClip(csv));
  for (MocapChannel& ch : clip.channels) ch.kind = v1::CHANNEL_KIND_POSITION;
  clip.channels.back().kind = v1::CHANNEL_KIND_OTHER;
  const Figure figure = ValueOrFail(FigureOf(clip));
  EXPECT_EQ(figure.kind, Figure::Kind::kMarkers);
  ASSERT_EQ(figure.nodes.size(), 1u);  // B has no Z: not drawn.
  EXPECT_EQ(figure.nodes[0].name, "A");
  EXPECT_EQ(figure.nodes[0].parent, -1);
  ASSERT_EQ(figure.nodes[0].translations.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(figure.nodes[0].translations[k].channel, k);
    EXPECT_EQ(figure.nodes[0].translations[k].axis, k);
  }
  EXPECT_EQ(figure.up_axis, 1);  // Not a C3D: y up.
  clip.format = ClipFormat::kC3d;
  EXPECT_EQ(ValueOrFail(FigureOf(clip)).up_axis, 2);
  // Channels of another kind: nothing to draw.
  for (MocapChannel& ch : clip.channels) ch.kind = v1::CHANNEL_KIND_OTHER;
  EXPECT_EQ(ValueOrFail(FigureOf(clip)).kind, Figure::Kind::kNone);
}

}  // namespace
}  // namespace smoothd::client
