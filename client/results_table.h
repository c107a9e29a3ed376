// The per-channel metrics table smooth, stream and batch print, and the JSON form.
#ifndef SMOOTHD_CLIENT_RESULTS_TABLE_H_
#define SMOOTHD_CLIENT_RESULTS_TABLE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "google/protobuf/message.h"
#include "google/protobuf/repeated_field.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::client {

// What the server chose or did per channel (rotation group, m, lambda, dof, chosen by, robust):
// the columns some result has, and each result's cells ("-" where it has nothing); the table's
// and the report's.
struct FitCells {
  std::vector<std::string> headers;
  std::vector<std::vector<std::string>> rows;  // One per result.
};
FitCells FitCellsOf(const google::protobuf::RepeatedPtrField<v1::ChannelResult>& results);

// A channel's gaps, as the table says them: "2 (14 fr) spline, 1 unfilled".
std::string GapsSummary(const v1::ChannelResult& result);

// channel, filter, [group, m, lambda, dof, chosen by, robust], SM10, SM11, %SM1, SM20, SM21,
// %SM2, RMS dev, max dev, [gaps], review; a bracketed column only when some channel fills it
// (group: the rotation group the channel was smoothed in). A line under the table names the
// rotation channels the server unwrapped.
std::string ResultsTable(const google::protobuf::RepeatedPtrField<v1::ChannelResult>& results);

// The rotation groups' metrics (RotationResult: geodesic angles, in each group's unit), under a
// title line: rotation, channels, SM10, SM11, %SM1, SM20, SM21, %SM2, RMS dev, max dev, review.
// Empty when there are none.
std::string RotationsTable(const google::protobuf::RepeatedPtrField<v1::RotationResult>& rotations);

// How many of them need review.
int64_t RotationsNeedingReview(
    const google::protobuf::RepeatedPtrField<v1::RotationResult>& rotations);

// "3 channel(s)", "1 rotation group(s)", "3 channel(s) and 1 rotation group(s)": what needs
// review, for the line under the tables.
std::string ReviewCount(int64_t channels, int64_t rotations);

// The message as JSON (proto field names, indented).
std::string ToJson(const google::protobuf::Message& message);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_RESULTS_TABLE_H_
