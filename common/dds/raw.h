#pragma once
/// Topics as raw serialized payloads, for the recorder and replay: a RawSample holds the bytes a
/// DDS writer put on the wire (the 4-byte CDR encapsulation header, then the XCDR1 body), taken
/// and written without deserialising. RawPubSubType wraps a topic's generated type support: same
/// type name and maximum size (so it matches the topic's real readers and writers), serialize /
/// deserialize are copies, and only the key of keyed types is computed through the real type.
///
///   Reader<RawSample> r(p, RawEndpoint("VehicleState", kAllNodesPartition));

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <fastdds/dds/topic/TopicDataType.hpp>

#include "common/dds/endpoint.h"

namespace meshsense::dds {

struct RawSample {
  std::vector<uint8_t> bytes;  ///< the serialized payload, encapsulation header included
};

class RawPubSubType final : public eprosima::fastdds::dds::TopicDataType {
 public:
  /// Takes ownership of `real`, the topic's generated type support.
  explicit RawPubSubType(eprosima::fastdds::dds::TopicDataType* real);
  ~RawPubSubType() override { real_->deleteData(scratch_); }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5 = false) override;

 private:
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> real_;
  std::mutex mutex_;
  void* scratch_;  // a real sample, for keys
};

/// One meshsense topic: its name, IDL type, whether it is per-node (partition "n<node>"), the
/// self-contained IDL text of its file (MCAP's omgidl schema) and its generated type support.
struct TopicInfo {
  std::string name;
  std::string type;  ///< fully qualified, e.g. "meshsense::msg::VehicleState"
  bool per_node = false;
  std::string_view idl;
  std::function<eprosima::fastdds::dds::TopicDataType*()> make_type;
};

/// Every topic of common/dds/topics.h.
const std::vector<TopicInfo>& AllTopics();
/// nullptr when `name` is no meshsense topic.
const TopicInfo* FindTopic(const std::string& name);

/// Raw readers/writers need the topic named: TopicTraits<RawSample> builds the type from it.
template <>
struct TopicTraits<RawSample> {
  using PubSubType = RawPubSubType;
  static constexpr const char* kName = "";
  static constexpr bool kPerNode = false;
  /// Throws std::invalid_argument for an unknown topic.
  static eprosima::fastdds::dds::TopicDataType* MakeType(const std::string& topic);
};

/// Options of a raw endpoint on `topic` (its own XML profile) in `partition`.
inline EndpointOptions RawEndpoint(const std::string& topic, const std::string& partition) {
  EndpointOptions o;
  o.topic = topic;
  o.profile = topic;
  o.partition = partition;
  return o;
}

}  // namespace meshsense::dds
