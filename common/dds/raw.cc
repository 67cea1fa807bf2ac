#include "common/dds/raw.h"

#include <cstring>
#include <stdexcept>

#include "meshsense/msg/idl_text.h"

namespace meshsense::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;

RawPubSubType::RawPubSubType(fdds::TopicDataType* real)
    : real_(real), scratch_(real->createData()) {
  setName(real_->getName());
  m_typeSize = real_->m_typeSize;
  m_isGetKeyDefined = real_->m_isGetKeyDefined;
}

bool RawPubSubType::serialize(void* data, SerializedPayload_t* payload) {
  const auto& b = static_cast<RawSample*>(data)->bytes;
  if (b.size() < 4 || b.size() > payload->max_size) return false;
  std::memcpy(payload->data, b.data(), b.size());
  payload->length = static_cast<uint32_t>(b.size());
  // Encapsulation identifier (big-endian octets 0-1): 0x0000 CDR_BE, 0x0001 CDR_LE.
  payload->encapsulation = b[1] == 0 ? CDR_BE : CDR_LE;
  return true;
}

bool RawPubSubType::deserialize(SerializedPayload_t* payload, void* data) {
  auto& b = static_cast<RawSample*>(data)->bytes;
  b.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<uint32_t()> RawPubSubType::getSerializedSizeProvider(void* data) {
  return [data] { return static_cast<uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
}

bool RawPubSubType::getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
                           bool force_md5) {
  if (!m_isGetKeyDefined) return false;
  auto& b = static_cast<RawSample*>(data)->bytes;
  std::lock_guard<std::mutex> lock(mutex_);
  SerializedPayload_t payload;
  payload.data = b.data();
  payload.length = payload.max_size = static_cast<uint32_t>(b.size());
  const bool ok =
      real_->deserialize(&payload, scratch_) && real_->getKey(scratch_, handle, force_md5);
  payload.data = nullptr;  // not ours to free
  return ok;
}

namespace {

template <class T>
TopicInfo Info(std::string_view idl) {
  using Traits = TopicTraits<T>;
  typename Traits::PubSubType probe;
  return {Traits::kName, probe.getName(), Traits::kPerNode, idl,
          [] { return new typename Traits::PubSubType(); }};
}

}  // namespace

const std::vector<TopicInfo>& AllTopics() {
  static const std::vector<TopicInfo> topics = {
      Info<msg::VehicleState>(msg::idl::k_vehicle),
      Info<msg::Plan>(msg::idl::k_vehicle),
      Info<msg::RssiMeasurement>(msg::idl::k_measurement),
      Info<msg::BearingMeasurement>(msg::idl::k_measurement),
      Info<msg::MeasurementBatch>(msg::idl::k_measurement),
      Info<msg::BackfillRequest>(msg::idl::k_measurement),
      Info<msg::DeliveryReport>(msg::idl::k_measurement),
      Info<msg::TargetEstimate>(msg::idl::k_estimate),
      Info<msg::Heartbeat>(msg::idl::k_mesh),
      Info<msg::LinkStatus>(msg::idl::k_mesh),
      Info<msg::LinkModel>(msg::idl::k_mesh),
      Info<msg::ServiceHealth>(msg::idl::k_health),
      Info<msg::SimClock>(msg::idl::k_health),
  };
  return topics;
}

const TopicInfo* FindTopic(const std::string& name) {
  for (const auto& t : AllTopics())
    if (t.name == name) return &t;
  return nullptr;
}

fdds::TopicDataType* TopicTraits<RawSample>::MakeType(const std::string& topic) {
  const TopicInfo* t = FindTopic(topic);
  if (!t) throw std::invalid_argument("'" + topic + "' is no meshsense topic");
  return new RawPubSubType(t->make_type());
}

}  // namespace meshsense::dds
