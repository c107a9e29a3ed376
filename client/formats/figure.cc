#include "client/formats/figure.h"

#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "client/formats/amc_format.h"
#include "client/formats/asf_skeleton.h"
#include "client/formats/bvh_format.h"

namespace smoothd::client {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
using Matrix = std::array<double, 9>;

std::map<std::string, int> ChannelIndex(const MocapClip& clip) {
  std::map<std::string, int> index;
  for (size_t c = 0; c < clip.channels.size(); ++c) index[clip.channels[c].name] = c;
  return index;
}

Matrix Multiply(const Matrix& a, const Matrix& b) {
  Matrix m{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) m[3 * r + c] += a[3 * r + k] * b[3 * k + c];
    }
  }
  return m;
}

Matrix AxisRotation(int axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  switch (axis) {
    case 0:
      return {1, 0, 0, 0, c, -s, 0, s, c};
    case 1:
      return {c, 0, s, 0, 1, 0, -s, 0, c};
    default:
      return {c, -s, 0, s, c, 0, 0, 0, 1};
  }
}

Matrix Transpose(const Matrix& m) { return {m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]}; }

// The axis a letter names: x, y or z in either case ("Xrotation"'s X, "rx"'s x).
std::optional<int> AxisOfLetter(char letter) {
  switch (absl::ascii_tolower(letter)) {
    case 'x':
      return 0;
    case 'y':
      return 1;
    case 'z':
      return 2;
  }
  return std::nullopt;
}

// BVH: the hierarchy the reader kept. A channel's kind (the reader's) says rotation or
// position, its name's first letter after the joint ("Xrotation") the axis.
Figure BvhFigure(const MocapClip& clip, const BvhLayout& layout) {
  Figure figure;
  figure.kind = Figure::Kind::kSkeleton;
  for (const BvhLayout::Joint& joint : layout.joints) {
    FigureNode& node = figure.nodes.emplace_back();
    node.name = joint.name;
    node.parent = joint.parent;
    node.offset = joint.offset;
    for (size_t c : joint.channels) {
      const MocapChannel& channel = clip.channels[c];
      const std::optional<int> axis = AxisOfLetter(channel.name[joint.name.size() + 1]);
      if (!axis.has_value()) continue;
      if (channel.kind == v1::CHANNEL_KIND_ROTATION_DEGREES) {
        node.rotations.push_back({static_cast<int>(c), *axis, kDegree});
      } else if (channel.kind == v1::CHANNEL_KIND_POSITION) {
        node.translations.push_back({static_cast<int>(c), *axis, 1.0});
      }
    }
  }
  return figure;
}

Matrix AsfAxis(const AsfSegment& segment, double unit) {
  // Extrinsic about axis_order's axes in turn: the last one's rotation leftmost.
  Matrix m = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (char letter : segment.axis_order) {
    const int axis = *AxisOfLetter(letter);
    m = Multiply(AxisRotation(axis, segment.axis[axis] * unit), m);
  }
  return m;
}

absl::StatusOr<Figure> AmcFigure(const MocapClip& clip, const AmcLayout& layout) {
  absl::StatusOr<AsfSkeleton> skeleton = ReadAsf(layout.asf_path);
  if (!skeleton.ok()) return skeleton.status();
  Figure figure;
  figure.kind = Figure::Kind::kSkeleton;
  figure.offset_in_own_frame = true;
  const double unit = skeleton->degrees ? kDegree : 1.0;
  const std::map<std::string, int> channel = ChannelIndex(clip);
  std::map<std::string, int> node_of;
  // Parents first: add a segment once its parent is in, until no segment is added.
  std::vector<bool> added(skeleton->segments.size(), false);
  for (bool progress = true; progress;) {
    progress = false;
    for (size_t s = 0; s < skeleton->segments.size(); ++s) {
      const AsfSegment& segment = skeleton->segments[s];
      if (added[s]) continue;
      const bool root = s == 0;
      if (!root && segment.parent.empty()) {
        added[s] = true;  // Not in the hierarchy: not drawn.
        continue;
      }
      if (!root && !node_of.contains(segment.parent)) continue;
      FigureNode node;
      node.name = segment.name;
      node.parent = root ? -1 : node_of[segment.parent];
      if (root) {
        node.offset = skeleton->root_position;
      } else {
        for (int k = 0; k < 3; ++k) node.offset[k] = segment.length * segment.direction[k];
      }
      node.pre = AsfAxis(segment, unit);
      node.post = Transpose(node.pre);
      for (auto dof = segment.dofs.rbegin(); dof != segment.dofs.rend(); ++dof) {
        const auto found = channel.find(absl::StrCat(segment.name, ".", *dof));
        if (found == channel.end() || dof->size() != 2) continue;
        const std::optional<int> axis = AxisOfLetter((*dof)[1]);
        if (!axis.has_value()) continue;
        if (absl::ascii_tolower((*dof)[0]) == 'r') {
          node.rotations.push_back({found->second, *axis, unit});
        } else {
          node.translations.insert(node.translations.begin(), {found->second, *axis, 1.0});
        }
      }
      node_of[segment.name] = static_cast<int>(figure.nodes.size());
      figure.nodes.push_back(std::move(node));
      added[s] = progress = true;
    }
  }
  for (size_t s = 0; s < skeleton->segments.size(); ++s) {
    if (!added[s]) {
      return absl::InvalidArgumentError(absl::StrCat(
          layout.asf_path, ": hierarchy: segment '", skeleton->segments[s].name,
          "' is its own ancestor (the :hierarchy section has a cycle): the skeleton cannot be "
          "drawn"));
    }
  }
  return figure;
}

// Channels "NAME.X", "NAME.Y", "NAME.Z" of kind position, in the order their NAME first
// appears.
Figure MarkerFigure(const MocapClip& clip) {
  Figure figure;
  std::map<std::string, int> node_of;
  for (size_t c = 0; c < clip.channels.size(); ++c) {
    const MocapChannel& ch = clip.channels[c];
    const size_t dot = ch.name.rfind('.');
    if (ch.kind != v1::CHANNEL_KIND_POSITION || dot == std::string::npos ||
        dot + 2 != ch.name.size()) {
      continue;
    }
    const std::optional<int> axis = AxisOfLetter(ch.name.back());
    if (!axis.has_value()) continue;
    const std::string name = ch.name.substr(0, dot);
    auto [it, inserted] = node_of.try_emplace(name, static_cast<int>(figure.nodes.size()));
    if (inserted) figure.nodes.emplace_back().name = name;
    figure.nodes[it->second].translations.push_back({static_cast<int>(c), *axis, 1.0});
  }
  // A marker is drawn when all three of its coordinates are channels.
  std::erase_if(figure.nodes, [](const FigureNode& n) { return n.translations.size() != 3; });
  if (!figure.nodes.empty()) figure.kind = Figure::Kind::kMarkers;
  figure.up_axis = clip.format == ClipFormat::kC3d ? 2 : 1;
  return figure;
}

}  // namespace

absl::StatusOr<Figure> FigureOf(const MocapClip& clip) {
  if (const auto* bvh = dynamic_cast<const BvhLayout*>(clip.layout.get())) {
    return BvhFigure(clip, *bvh);
  }
  if (const auto* amc = dynamic_cast<const AmcLayout*>(clip.layout.get())) {
    return AmcFigure(clip, *amc);
  }
  return MarkerFigure(clip);
}

}  // namespace smoothd::client
