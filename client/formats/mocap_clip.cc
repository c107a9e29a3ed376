#include "client/formats/mocap_clip.h"

#include <filesystem>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/formats/amc_format.h"
#include "client/formats/bvh_format.h"
#include "client/formats/csv_format.h"

namespace smoothd::client {

std::optional<ClipFormat> FormatFromPath(const std::string& path) {
  const std::string ext = absl::AsciiStrToLower(std::filesystem::path(path).extension().string());
  if (ext == ".bvh") return ClipFormat::kBvh;
  if (ext == ".amc") return ClipFormat::kAmc;
  if (ext == ".csv") return ClipFormat::kCsv;
  return std::nullopt;
}

absl::StatusOr<MocapClip> ReadClip(const std::string& path, const ReadOptions& options) {
  const std::optional<ClipFormat> format = FormatFromPath(path);
  if (!format) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": unknown clip format; expected .bvh, .amc or .csv"));
  }
  switch (*format) {
    case ClipFormat::kBvh:
      return ReadBvh(path);
    case ClipFormat::kAmc:
      return ReadAmc(path, options.asf_path);
    case ClipFormat::kCsv:
      return ReadCsv(path, options.csv_frame_rate);
  }
  return absl::InternalError("unreachable");
}

absl::Status WriteClip(const MocapClip& clip, const std::string& path,
                       std::optional<ClipFormat> format) {
  switch (format.value_or(clip.format)) {
    case ClipFormat::kBvh:
      return WriteBvh(clip, path);
    case ClipFormat::kAmc:
      return WriteAmc(clip, path);
    case ClipFormat::kCsv:
      return WriteCsv(clip, path);
  }
  return absl::InternalError("unreachable");
}

}  // namespace smoothd::client
