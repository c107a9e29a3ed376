// The registry (server/filters/): one descriptor a FilterSpec field, in the proto's order, each
// reading its message with core's parameter table. The proto, the tables and the descriptors
// are written apart; these tests are what keeps them one: a field without a row, a row without
// a field, an enum value without a choice, a FilterSpec field without a descriptor all fail here.
#include <set>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "server/filters/proto_params.h"
#include "server/filters/registry.h"

namespace smoothd::server {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;

// FilterSpec's `filter` oneof, in declaration order.
std::vector<const FieldDescriptor*> FilterSpecFields() {
  const google::protobuf::OneofDescriptor* oneof =
      v1::FilterSpec::descriptor()->FindOneofByName("filter");
  std::vector<const FieldDescriptor*> fields;
  for (int i = 0; i < oneof->field_count(); ++i) fields.push_back(oneof->field(i));
  return fields;
}

// Every number, bool and enum field of `message`, by path, through its message fields.
void Leaves(const Descriptor& message, const std::string& prefix, std::set<std::string>& out) {
  for (int i = 0; i < message.field_count(); ++i) {
    const FieldDescriptor& f = *message.field(i);
    const std::string path = prefix.empty() ? f.name() : absl::StrCat(prefix, ".", f.name());
    if (f.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      Leaves(*f.message_type(), path, out);
    } else {
      out.insert(path);
    }
  }
}

TEST(FilterRegistryTest, HasOneDescriptorPerFilterSpecFieldInTheProtosOrder) {
  const std::vector<const FieldDescriptor*> fields = FilterSpecFields();
  ASSERT_EQ(Filters().size(), fields.size());
  for (size_t i = 0; i < fields.size(); ++i) {
    EXPECT_EQ(Filters()[i]->name(), fields[i]->name());
    EXPECT_EQ(&Filters()[i]->field(), fields[i]);
    EXPECT_EQ(FindFilter(fields[i]->number()), Filters()[i]);
  }
  EXPECT_EQ(FindFilter(31), nullptr);  // FilterSpec keeps 11-31 free.
}

TEST(FilterRegistryTest, EveryParameterRowIsAFieldOfItsTypeAndEveryFieldARow) {
  for (const Filter* filter : Filters()) {
    SCOPED_TRACE(filter->name());
    const Descriptor& message = *filter->field().message_type();
    std::set<std::string> leaves;
    Leaves(message, "", leaves);
    std::set<std::string> rows;
    for (const ParamInfo& info : filter->parameters()) {
      SCOPED_TRACE(info.name);
      rows.insert(info.name);
      const FieldDescriptor* field = FieldAtPath(message, info.name);
      ASSERT_NE(field, nullptr);
      switch (info.type) {
        case ParamType::kInt:
          EXPECT_TRUE(field->cpp_type() == FieldDescriptor::CPPTYPE_INT32 ||
                      field->cpp_type() == FieldDescriptor::CPPTYPE_INT64);
          break;
        case ParamType::kDouble:
          EXPECT_EQ(field->cpp_type(), FieldDescriptor::CPPTYPE_DOUBLE);
          break;
        case ParamType::kBool:
          EXPECT_EQ(field->cpp_type(), FieldDescriptor::CPPTYPE_BOOL);
          break;
        case ParamType::kEnum: {
          ASSERT_EQ(field->cpp_type(), FieldDescriptor::CPPTYPE_ENUM);
          // Core's choices and the proto's values (but PREFIX_UNSPECIFIED) are the same set.
          for (const std::string& choice : info.spec.choices) {
            EXPECT_NE(EnumValueOf(*field->enum_type(), choice), nullptr) << choice;
          }
          EXPECT_EQ(static_cast<int>(info.spec.choices.size()),
                    field->enum_type()->value_count() - 1);
          break;
        }
      }
    }
    EXPECT_EQ(rows, leaves) << "the message's fields and the table's rows differ";
  }
}

TEST(FilterRegistryTest, ResolvesEachFilterToItsOwnDescriptor) {
  for (const Filter* filter : Filters()) {
    v1::FilterSpec spec;
    spec.GetReflection()->MutableMessage(&spec, &filter->field());
    if (filter->name() == "bspline") spec.mutable_bspline()->set_control_points(10);
    absl::StatusOr<ResolvedFilter> resolved = ResolveFilter(spec, FilterUse::kOffline, "f");
    ASSERT_TRUE(resolved.ok()) << filter->name() << ": " << resolved.status();
    EXPECT_EQ(&FilterOf(*resolved), filter);
    absl::StatusOr<ResolvedFilter> streamed = ResolveFilter(spec, FilterUse::kStreaming, "f");
    EXPECT_EQ(streamed.ok(), filter->streams()) << filter->name();
    if (filter->streams()) {
      EXPECT_TRUE(filter->Stream(*streamed, 120.0).ok()) << filter->name();
    } else {
      EXPECT_EQ(streamed.status().message(),
                absl::StrCat("f.", filter->name(), ": ", filter->offline_reason(),
                             "; use SmoothClip, or a causal filter (none, moving_average, "
                             "kalman, one_euro, constant_velocity) here"));
    }
  }
}

}  // namespace
}  // namespace smoothd::server
