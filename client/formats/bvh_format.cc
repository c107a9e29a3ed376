#include "client/formats/bvh_format.h"

#include <algorithm>
#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "client/formats/clip_checks.h"
#include "client/formats/text_file.h"

namespace smoothd::client {
namespace {

// Deeper than any skeleton; bounds the recursion on a hostile file.
constexpr int kMaxJointDepth = 256;

struct Token {
  absl::string_view text;
  size_t line;
};

v1::ChannelKind BvhChannelKind(absl::string_view channel) {
  if (absl::EndsWithIgnoreCase(channel, "rotation")) return v1::CHANNEL_KIND_ROTATION_DEGREES;
  if (absl::EndsWithIgnoreCase(channel, "position")) return v1::CHANNEL_KIND_POSITION;
  return v1::CHANNEL_KIND_OTHER;
}

// 'X', 'Y' or 'Z' for "Xrotation" .. "Zrotation" (any case); 0 for anything else.
char RotationAxis(absl::string_view channel) {
  if (channel.size() != 9 || !absl::EndsWithIgnoreCase(channel, "rotation")) return 0;
  const char axis = absl::ascii_toupper(static_cast<unsigned char>(channel[0]));
  return axis == 'X' || axis == 'Y' || axis == 'Z' ? axis : 0;
}

struct Hierarchy {
  std::vector<MocapChannel> channels;
  std::vector<RotationGroupInfo> rotation_groups;
  std::vector<BvhLayout::Joint> joints;
};

// Recursive descent over the HIERARCHY's tokens: braces and keywords may share lines.
class HierarchyParser {
 public:
  HierarchyParser(const TextFile& file, size_t motion_line)
      : file_(file), motion_line_(motion_line) {
    for (size_t i = 0; i < motion_line; ++i) {
      for (absl::string_view word : SplitWords(file.lines[i])) tokens_.push_back({word, i});
    }
  }

  absl::StatusOr<Hierarchy> Parse() {
    if (tokens_.empty() || !absl::EqualsIgnoreCase(tokens_[0].text, "HIERARCHY")) {
      return ErrorAt(0, "expected HIERARCHY at the start of a BVH file");
    }
    next_ = 1;
    while (next_ < tokens_.size()) {
      const Token& keyword = tokens_[next_++];
      if (!absl::EqualsIgnoreCase(keyword.text, "ROOT")) {
        return ErrorAt(keyword.line, absl::StrCat("expected ROOT, found '", keyword.text, "'"));
      }
      if (absl::Status s = ParseJoint("ROOT", 0, -1); !s.ok()) return s;
    }
    if (hierarchy_.channels.empty()) {
      return ErrorAt(motion_line_, "expected a ROOT joint before MOTION");
    }
    return std::move(hierarchy_);
  }

 private:
  absl::Status ErrorAt(size_t line, absl::string_view what) const {
    return LineError(file_, line, what);
  }

  // Where the hierarchy stops: MOTION, or the end of the file if it has none.
  size_t EndLine() const {
    return motion_line_ < file_.lines.size() ? motion_line_ : file_.lines.size() - 1;
  }
  absl::string_view EndWhat() const {
    return motion_line_ < file_.lines.size() ? "MOTION" : "the end of the file";
  }

  // After a ROOT or JOINT keyword: its name, then "{ ... }".
  absl::Status ParseJoint(absl::string_view kind, int depth, int parent) {
    if (depth > kMaxJointDepth) return ErrorAt(tokens_[next_ - 1].line, "joints nested too deep");
    if (next_ >= tokens_.size())
      return ErrorAt(EndLine(), absl::StrCat("expected a name after ", kind));
    const Token name = tokens_[next_++];
    const std::string what = absl::StrCat(kind, " ", name.text);
    const int joint = static_cast<int>(hierarchy_.joints.size());
    hierarchy_.joints.push_back({std::string(name.text), parent, {0, 0, 0}, {}});
    if (absl::Status s = Expect("{", absl::StrCat("after ", what)); !s.ok()) return s;
    while (next_ < tokens_.size()) {
      const Token& t = tokens_[next_++];
      if (t.text == "}") return absl::OkStatus();
      absl::Status s;
      if (absl::EqualsIgnoreCase(t.text, "OFFSET")) {
        s = ParseOffset(what, t.line, hierarchy_.joints[joint].offset);
      } else if (absl::EqualsIgnoreCase(t.text, "CHANNELS")) {
        s = ParseChannels(name.text, what, t.line, joint);
      } else if (absl::EqualsIgnoreCase(t.text, "JOINT")) {
        s = ParseJoint("JOINT", depth + 1, joint);
      } else if (absl::EqualsIgnoreCase(t.text, "End")) {
        s = ParseEndSite(what, joint);
      } else {
        s = ErrorAt(t.line, absl::StrCat("unexpected '", t.text, "' in ", what,
                                         ": expected OFFSET, CHANNELS, JOINT, End Site or '}'"));
      }
      if (!s.ok()) return s;
    }
    return ErrorAt(EndLine(), absl::StrCat("expected '}' closing ", what, " before ", EndWhat()));
  }

  absl::Status ParseEndSite(const std::string& parent, int joint) {
    if (absl::Status s = Expect("Site", "after End"); !s.ok()) return s;
    const std::string what = absl::StrCat("End Site of ", parent);
    hierarchy_.joints.push_back(
        {absl::StrCat(hierarchy_.joints[joint].name, ".end"), joint, {0, 0, 0}, {}});
    std::array<double, 3>& offset = hierarchy_.joints.back().offset;
    if (absl::Status s = Expect("{", absl::StrCat("after ", what)); !s.ok()) return s;
    if (absl::Status s = Expect("OFFSET", absl::StrCat("in ", what)); !s.ok()) return s;
    if (absl::Status s = ParseOffset(what, tokens_[next_ - 1].line, offset); !s.ok()) return s;
    return Expect("}", absl::StrCat("closing ", what));
  }

  absl::Status ParseOffset(const std::string& what, size_t line, std::array<double, 3>& offset) {
    for (int i = 0; i < 3; ++i, ++next_) {
      const std::optional<double> v =
          next_ < tokens_.size() ? ParseNumber(tokens_[next_].text) : std::nullopt;
      if (!v.has_value()) {
        return ErrorAt(next_ < tokens_.size() ? tokens_[next_].line : line,
                       absl::StrCat("expected 3 numbers after OFFSET in ", what));
      }
      offset[i] = *v;
    }
    return absl::OkStatus();
  }

  // The names must share the CHANNELS line: otherwise a short list would swallow the next
  // JOINT as a channel name, and the error would point far from the mistake.
  absl::Status ParseChannels(absl::string_view joint, const std::string& what, size_t line,
                             int index) {
    int count = 0;
    if (next_ >= tokens_.size() || !absl::SimpleAtoi(tokens_[next_].text, &count) || count < 0) {
      return ErrorAt(line, absl::StrCat("expected a channel count after CHANNELS in ", what));
    }
    ++next_;
    std::vector<MocapChannel>& channels = hierarchy_.channels;
    RotationGroupInfo group{
        std::string(joint), {}, v1::ROTATION_FORM_EULER_INTRINSIC, "", v1::ANGLE_UNIT_DEGREES};
    bool rotations_only_named_axes = true;
    for (int i = 0; i < count; ++i, ++next_) {
      if (next_ >= tokens_.size() || tokens_[next_].line != line) {
        return ErrorAt(line, absl::StrCat("CHANNELS of ", what, " declares ", count,
                                          " channels but names ", i));
      }
      const absl::string_view channel = tokens_[next_].text;
      const v1::ChannelKind kind = BvhChannelKind(channel);
      if (kind == v1::CHANNEL_KIND_ROTATION_DEGREES) {
        const char axis = RotationAxis(channel);
        rotations_only_named_axes &= axis != 0 && group.order.find(axis) == std::string::npos;
        if (axis != 0) group.order.push_back(axis);
        group.channels.push_back(channels.size());
      }
      hierarchy_.joints[index].channels.push_back(channels.size());
      channels.push_back({absl::StrCat(joint, ".", channel), kind});
    }
    // The CHANNELS order is the order of the rotations, each about the axes the previous ones
    // moved: intrinsic Euler angles in that order (smoothd.proto's EULER_INTRINSIC, scipy's
    // upper-case from_euler), in degrees. The shared 01_01.bvh, CMU's conversion of 01_01.amc,
    // agrees with the AMC so read (amc_format_test).
    if (group.channels.size() == 3 && rotations_only_named_axes &&
        std::none_of(hierarchy_.rotation_groups.begin(), hierarchy_.rotation_groups.end(),
                     [&](const RotationGroupInfo& g) { return g.name == group.name; })) {
      hierarchy_.rotation_groups.push_back(std::move(group));
    }
    return absl::OkStatus();
  }

  absl::Status Expect(absl::string_view text, absl::string_view where) {
    if (next_ >= tokens_.size()) {
      return ErrorAt(EndLine(),
                     absl::StrCat("expected '", text, "' ", where, ", found ", EndWhat()));
    }
    const Token& t = tokens_[next_++];
    if (!absl::EqualsIgnoreCase(t.text, text)) {
      return ErrorAt(t.line,
                     absl::StrCat("expected '", text, "' ", where, ", found '", t.text, "'"));
    }
    return absl::OkStatus();
  }

  const TextFile& file_;
  size_t motion_line_;
  std::vector<Token> tokens_;
  size_t next_ = 0;
  Hierarchy hierarchy_;
};

// The text of `line` before `word` (a view into it): "Frame Time:\t" for the frame time.
std::string LabelBefore(absl::string_view line, absl::string_view word) {
  return std::string(line.substr(0, static_cast<size_t>(word.data() - line.data())));
}

}  // namespace

absl::StatusOr<MocapClip> ReadBvh(const std::string& path) {
  absl::StatusOr<TextFile> file = ReadTextFile(path);
  if (!file.ok()) return file.status();
  const std::vector<std::string>& lines = file->lines;
  if (lines.empty()) return LineError(*file, 0, "expected HIERARCHY, the file is empty");

  size_t motion = 0;
  while (motion < lines.size()) {
    const std::vector<absl::string_view> words = SplitWords(lines[motion]);
    if (!words.empty() && absl::EqualsIgnoreCase(words[0], "MOTION")) break;
    ++motion;
  }
  HierarchyParser hierarchy(*file, motion);
  absl::StatusOr<Hierarchy> parsed = hierarchy.Parse();
  if (!parsed.ok()) return parsed.status();
  std::vector<MocapChannel>* channels = &parsed->channels;
  if (motion == lines.size())
    return LineError(*file, lines.size() - 1, "expected MOTION after the hierarchy");

  auto layout = std::make_shared<BvhLayout>();
  layout->header_lines.assign(lines.begin(),
                              lines.begin() + static_cast<std::ptrdiff_t>(motion) + 1);
  layout->eol = file->eol;
  layout->final_eol = file->final_eol;
  for (const MocapChannel& c : *channels) layout->channel_names.push_back(c.name);
  layout->joints = std::move(parsed->joints);

  size_t i = motion + 1;
  while (i < lines.size() && IsBlank(lines[i])) ++i;
  std::vector<absl::string_view> words =
      i < lines.size() ? SplitWords(lines[i]) : std::vector<absl::string_view>{};
  if (words.size() != 2 || !absl::EqualsIgnoreCase(words[0], "Frames:") ||
      !absl::SimpleAtoi(words[1], &layout->declared_frames) || layout->declared_frames < 0) {
    return LineError(*file, std::min(i, lines.size() - 1), "expected 'Frames: COUNT' after MOTION");
  }
  layout->frames_label = LabelBefore(lines[i], words[1]);
  ++i;
  while (i < lines.size() && IsBlank(lines[i])) ++i;
  words = i < lines.size() ? SplitWords(lines[i]) : std::vector<absl::string_view>{};
  std::optional<double> frame_time;
  if (words.size() == 3 && absl::EqualsIgnoreCase(words[0], "Frame") &&
      absl::EqualsIgnoreCase(words[1], "Time:")) {
    frame_time = ParseNumber(words[2]);
  }
  if (!frame_time || *frame_time <= 0) {
    return LineError(*file, std::min(i, lines.size() - 1),
                     "expected 'Frame Time: SECONDS' (> 0) after Frames");
  }
  layout->frame_time_line = lines[i];
  layout->frame_time_label = LabelBefore(lines[i], words[2]);
  layout->frame_rate = 1.0 / *frame_time;

  MocapClip clip;
  clip.format = ClipFormat::kBvh;
  clip.frame_rate = layout->frame_rate;
  clip.channels = std::move(*channels);
  clip.rotation_groups = std::move(parsed->rotation_groups);
  const size_t width = clip.channels.size();
  clip.samples.reserve((lines.size() - i) * width);  // Not "Frames:", which may lie.
  for (++i; i < lines.size(); ++i) {
    words = SplitWords(lines[i]);
    if (words.empty()) continue;  // Blender skips blank lines too.
    const int64_t frame = clip.frames + 1;
    if (frame == 1) layout->motion_indent = LabelBefore(lines[i], words[0]);
    if (words.size() != width) {
      return LineError(*file, i,
                       absl::StrCat("frame ", frame, " has ", words.size(),
                                    " values, the hierarchy declares ", width, " channels"));
    }
    for (size_t c = 0; c < width; ++c) {
      const std::optional<double> v = ParseNumber(words[c]);
      if (!v) {
        return LineError(*file, i,
                         absl::StrCat("frame ", frame, ", channel '", clip.channels[c].name,
                                      "': expected a number, found '", words[c], "'"));
      }
      clip.samples.push_back(*v);
    }
    ++clip.frames;
  }
  clip.layout = std::move(layout);
  return clip;
}

absl::Status WriteBvh(const MocapClip& clip, const std::string& path) {
  const auto* layout = dynamic_cast<const BvhLayout*>(clip.layout.get());
  if (layout == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("write ", path,
                     ": BVH is written from a clip read from a BVH file (it gives the hierarchy); "
                     "this one was not"));
  }
  if (absl::Status s = CheckClipShape(clip, path); !s.ok()) return s;
  if (absl::Status s = CheckChannelNames(clip, layout->channel_names, path); !s.ok()) return s;
  if (absl::Status s = CheckAllFinite(clip, path, "BVH"); !s.ok()) return s;

  const std::string& eol = layout->eol;
  std::string out;
  out.reserve(clip.samples.size() * 10);
  for (const std::string& line : layout->header_lines) absl::StrAppend(&out, line, eol);
  absl::StrAppend(&out, layout->frames_label, clip.frames, eol);
  if (clip.frame_rate == layout->frame_rate) {
    absl::StrAppend(&out, layout->frame_time_line, eol);
  } else {
    absl::StrAppend(&out, layout->frame_time_label, FormatNumber(1.0 / clip.frame_rate), eol);
  }
  const size_t width = clip.channels.size();
  for (int64_t f = 0; f < clip.frames; ++f) {
    out += layout->motion_indent;
    for (size_t c = 0; c < width; ++c) {
      if (c > 0) out += ' ';
      AppendNumber(out, clip.samples[static_cast<size_t>(f) * width + c]);
    }
    out += eol;
  }
  MatchFinalEol(out, eol, layout->final_eol);
  return WriteTextFile(path, out);
}

}  // namespace smoothd::client
