#include <gtest/gtest.h>

#include <sstream>

#include "services/record/record_core.h"

namespace meshsense::record {
namespace {

TEST(Recorder, OneChannelPerTopicAndPartitionOneSchemaPerType) {
  std::ostringstream out;
  Recorder r(out, {});
  const ChannelKey a1{"VehicleState", "meshsense::msg::VehicleState", "idl-v", "n1"};
  const ChannelKey a2{"VehicleState", "meshsense::msg::VehicleState", "idl-v", "n2"};
  const ChannelKey e{"TargetEstimate", "meshsense::msg::TargetEstimate", "idl-e", ""};
  const uint16_t c1 = r.Channel(a1), c2 = r.Channel(a2), c3 = r.Channel(e);
  EXPECT_EQ(r.Channel(a1), c1);
  EXPECT_NE(c1, c2);
  const uint8_t payload[8] = {0, 1, 0, 0, 42, 0, 0, 0};
  r.Write(c1, 2000, 1900, payload, sizeof(payload));
  r.Write(c2, 2001, 1901, payload, sizeof(payload));
  r.Write(c3, 2002, -5, payload, sizeof(payload));  // a negative time is clamped to 0
  r.Close();
  const std::string file = out.str();
  mcap::Reader reader(file);
  ASSERT_EQ(reader.schemas().size(), 2u);
  ASSERT_EQ(reader.channels().size(), 3u);
  const auto& ch1 = reader.channels().at(c1);
  EXPECT_EQ(ch1.topic, "VehicleState");
  EXPECT_EQ(ch1.message_encoding, "cdr");
  EXPECT_EQ(ch1.metadata.at("partition"), "n1");
  EXPECT_EQ(ch1.schema_id, reader.channels().at(c2).schema_id);
  EXPECT_TRUE(reader.channels().at(c3).metadata.empty());
  const auto& schema = reader.schemas().at(ch1.schema_id);
  EXPECT_EQ(schema.name, "meshsense::msg::VehicleState");
  EXPECT_EQ(schema.encoding, "omgidl");
  EXPECT_EQ(schema.data, "idl-v");
  std::vector<uint64_t> publish;
  reader.ReadMessages([&](const mcap::MessageView& m) {
    EXPECT_EQ(m.data, std::string_view(reinterpret_cast<const char*>(payload), sizeof(payload)));
    publish.push_back(m.publish_time);
  });
  EXPECT_EQ(publish, (std::vector<uint64_t>{1900, 1901, 0}));
}

TEST(ParseTopics, ListsCommasAndUnknownNames) {
  const std::vector<std::string> known = {"A", "B", "C"};
  EXPECT_EQ(ParseTopics({}, known), known);
  EXPECT_EQ(ParseTopics({"C,A", "A"}, known), (std::vector<std::string>{"C", "A"}));
  EXPECT_EQ(ParseTopics({"B C"}, known), (std::vector<std::string>{"B", "C"}));
  EXPECT_THROW(ParseTopics({"A,D"}, known), std::invalid_argument);
}

TEST(ReplaySchedule, ScalesRecordedGapsBySpeed) {
  ReplaySchedule twice(2.0, 1'000);
  EXPECT_EQ(twice.DueNs(5'000'000'000), 1'000);
  EXPECT_EQ(twice.DueNs(7'000'000'000), 1'000 + 1'000'000'000);
  EXPECT_EQ(twice.DueNs(4'000'000'000), 1'000);  // a clock step back is not waited for
  ReplaySchedule fast(0.0, 1'000);
  fast.DueNs(1);
  EXPECT_EQ(fast.DueNs(9'000'000'000), 1'000);
}

}  // namespace
}  // namespace meshsense::record
