#include "client/formats/asf_skeleton.h"

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "client/formats/text_file.h"

namespace smoothd::client {
namespace {

bool IsRootDof(absl::string_view d) {
  for (absl::string_view ok : {"TX", "TY", "TZ", "RX", "RY", "RZ"}) {
    if (absl::EqualsIgnoreCase(d, ok)) return true;
  }
  return false;
}

bool IsBoneDof(absl::string_view d) {
  for (absl::string_view ok : {"rx", "ry", "rz", "tx", "ty", "tz", "l"}) {
    if (absl::EqualsIgnoreCase(d, ok)) return true;
  }
  return false;
}

// words[1..3] as three numbers.
bool ReadVector(const std::vector<absl::string_view>& words, std::array<double, 3>& out) {
  if (words.size() < 4) return false;
  for (size_t k = 0; k < 3; ++k) {
    if (!absl::SimpleAtod(words[k + 1], &out[k])) return false;
  }
  return true;
}

// "XYZ": three of X, Y, Z (any case), each once.
bool IsAxisOrder(absl::string_view order) {
  if (order.size() != 3) return false;
  const std::string upper = absl::AsciiStrToUpper(order);
  return upper.find('X') != std::string::npos && upper.find('Y') != std::string::npos &&
         upper.find('Z') != std::string::npos;
}

}  // namespace

const AsfSegment* AsfSkeleton::Find(const std::string& name) const {
  for (const AsfSegment& s : segments) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

absl::StatusOr<AsfSkeleton> ReadAsf(const std::string& path) {
  absl::StatusOr<TextFile> file = ReadTextFile(path);
  if (!file.ok()) return file.status();
  AsfSkeleton skeleton;
  skeleton.path = path;
  skeleton.segments.emplace_back().name = "root";

  absl::string_view section;
  bool in_bone = false;
  size_t bone_line = 0;
  AsfSegment bone;
  std::vector<std::pair<size_t, std::vector<absl::string_view>>> hierarchy;  // Line, words.
  for (size_t i = 0; i < file->lines.size(); ++i) {
    const std::vector<absl::string_view> words = SplitWords(file->lines[i]);
    if (words.empty() || words[0][0] == '#') continue;
    if (words[0][0] == ':') {
      if (in_bone)
        return LineError(
            *file, i,
            absl::StrCat("expected 'end' closing the bone begun on line ", bone_line + 1));
      section = words[0];
      continue;
    }
    if (section == ":units" && words[0] == "angle") {
      if (words.size() != 2 || (words[1] != "deg" && words[1] != "rad")) {
        return LineError(*file, i, "expected 'angle deg' or 'angle rad'");
      }
      skeleton.degrees = words[1] == "deg";
    } else if (section == ":root" && words[0] == "order") {
      for (size_t w = 1; w < words.size(); ++w) {
        if (!IsRootDof(words[w])) {
          return LineError(
              *file, i,
              absl::StrCat("root order: expected TX TY TZ RX RY RZ, found '", words[w], "'"));
        }
        skeleton.segments[0].dofs.emplace_back(words[w]);
      }
    } else if (section == ":root" && (words[0] == "position" || words[0] == "orientation")) {
      std::array<double, 3>& to =
          words[0] == "position" ? skeleton.root_position : skeleton.segments[0].axis;
      if (!ReadVector(words, to)) {
        return LineError(*file, i, absl::StrCat("expected '", words[0], " X Y Z'"));
      }
    } else if (section == ":root" && words[0] == "axis") {
      if (words.size() != 2 || !IsAxisOrder(words[1])) {
        return LineError(*file, i, "root axis: expected an order of X, Y and Z ('axis XYZ')");
      }
      skeleton.segments[0].axis_order = absl::AsciiStrToUpper(words[1]);
    } else if (section == ":hierarchy") {
      if (words[0] == "begin" || words[0] == "end") continue;
      hierarchy.emplace_back(i, words);
    } else if (section == ":bonedata") {
      if (words[0] == "begin") {
        if (in_bone)
          return LineError(
              *file, i,
              absl::StrCat("expected 'end' before 'begin' (bone of line ", bone_line + 1, ")"));
        in_bone = true;
        bone_line = i;
        bone = AsfSegment{};
      } else if (words[0] == "end") {
        if (!in_bone) return LineError(*file, i, "'end' without 'begin'");
        if (bone.name.empty())
          return LineError(*file, i,
                           absl::StrCat("the bone begun on line ", bone_line + 1, " has no name"));
        if (skeleton.Find(bone.name) != nullptr)
          return LineError(*file, i, absl::StrCat("bone '", bone.name, "' is defined twice"));
        skeleton.segments.push_back(std::move(bone));
        in_bone = false;
      } else if (in_bone && words[0] == "name") {
        if (words.size() != 2) return LineError(*file, i, "expected 'name BONE'");
        bone.name = std::string(words[1]);
      } else if (in_bone && words[0] == "dof") {
        for (size_t w = 1; w < words.size(); ++w) {
          if (!IsBoneDof(words[w])) {
            return LineError(
                *file, i,
                absl::StrCat("dof: expected rx ry rz tx ty tz or l, found '", words[w], "'"));
          }
          bone.dofs.emplace_back(words[w]);
        }
      } else if (in_bone && words[0] == "direction") {
        if (!ReadVector(words, bone.direction)) {
          return LineError(*file, i, "expected 'direction X Y Z'");
        }
      } else if (in_bone && words[0] == "length") {
        if (words.size() != 2 || !absl::SimpleAtod(words[1], &bone.length)) {
          return LineError(*file, i, "expected 'length L'");
        }
      } else if (in_bone && words[0] == "axis") {
        if (!ReadVector(words, bone.axis) || words.size() != 5 || !IsAxisOrder(words[4])) {
          return LineError(*file, i, "expected 'axis A B C ORDER' (ORDER of X, Y and Z)");
        }
        bone.axis_order = absl::AsciiStrToUpper(words[4]);
      }
    }
  }
  if (in_bone) {
    return LineError(*file, file->lines.empty() ? 0 : file->lines.size() - 1,
                     absl::StrCat("expected 'end' closing the bone begun on line ", bone_line + 1));
  }
  // ":hierarchy": "PARENT CHILD...", each name a segment, each child given one parent.
  for (const auto& [line, words] : hierarchy) {
    if (skeleton.Find(std::string(words[0])) == nullptr) {
      return LineError(*file, line, absl::StrCat("hierarchy: no segment '", words[0], "'"));
    }
    for (size_t w = 1; w < words.size(); ++w) {
      AsfSegment* child = nullptr;
      for (AsfSegment& s : skeleton.segments) {
        if (s.name == words[w]) child = &s;
      }
      if (child == nullptr || child->name == "root") {
        return LineError(*file, line,
                         absl::StrCat("hierarchy: '", words[w], "' is not a bone of the skeleton"));
      }
      if (!child->parent.empty()) {
        return LineError(*file, line,
                         absl::StrCat("hierarchy: '", words[w], "' already has the parent '",
                                      child->parent, "'"));
      }
      child->parent = std::string(words[0]);
    }
  }
  return skeleton;
}

}  // namespace smoothd::client
