#pragma once
/// Typed RAII DDS endpoints. A Writer<T> / Reader<T> owns its DataWriter / DataReader and deletes
/// it on destruction; the Participant (which must outlive them) owns topics, publishers,
/// subscribers. QoS comes from the topic's XML profile (TopicTraits<T>::kName unless another is
/// named).

#include <algorithm>
#include <functional>
#include <stdexcept>
#include <string>

#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "common/dds/participant.h"
#include "common/dds/topics.h"

namespace meshsense::dds {

struct EndpointOptions {
  std::string topic;    ///< topic name; empty: TopicTraits<T>::kName
  std::string profile;  ///< XML data_writer/data_reader profile; empty: TopicTraits<T>::kName
  /// DDS partition; empty: the topic's own (NodePartition(node_id) for writers and
  /// kAllNodesPartition for readers of per-node topics, the default partition otherwise).
  std::string partition;

  /// KEEP_LAST readers/writers keep at least this many samples per instance (0: the profile's).
  int32_t min_depth = 0;

  static EndpointOptions Topic(std::string name) {
    EndpointOptions o;
    o.topic = std::move(name);
    return o;
  }
  /// The topic's own endpoint with another XML profile (a particular reader's QoS).
  static EndpointOptions Profile(std::string name) {
    EndpointOptions o;
    o.profile = std::move(name);
    return o;
  }
  /// A writer speaking for node `node` (its partition "n<node>"): a test rig or tool standing in
  /// for that node's service.
  static EndpointOptions AsNode(uint32_t node) {
    EndpointOptions o;
    o.partition = NodePartition(node);
    return o;
  }
};

/// Fast DDS's default resource limits allow 10 instances per endpoint: a keyed topic with more
/// keys (ServiceHealth of 14 services, LinkStatus of 20 links) silently loses the rest. Raised to
/// 256 instances, at least `depth` samples each, unless the profile sets its own limits.
inline void WidenResourceLimits(eprosima::fastdds::dds::ResourceLimitsQosPolicy& r,
                                const eprosima::fastdds::dds::HistoryQosPolicy& h) {
  constexpr int32_t kDefaultInstances = 10, kInstances = 256;
  if (h.kind != eprosima::fastdds::dds::KEEP_LAST_HISTORY_QOS) return;      // KEEP_ALL: as profiled
  if (r.max_instances <= 0 || r.max_instances > kDefaultInstances) return;  // set by the profile
  // KEEP_LAST never holds more than depth per instance; Fast DDS requires
  // max_samples >= max_instances * max_samples_per_instance.
  r.max_instances = kInstances;
  r.max_samples_per_instance = std::max(1, h.depth);
  r.max_samples = std::max(r.max_samples, r.max_instances * r.max_samples_per_instance);
}

/// A new type support for topic `topic` of samples T: the generated one, unless the traits build
/// it from the topic name (RawSample, common/dds/raw.h).
template <class T>
eprosima::fastdds::dds::TopicDataType* NewTypeSupport(const std::string& topic) {
  if constexpr (requires { TopicTraits<T>::MakeType(topic); })
    return TopicTraits<T>::MakeType(topic);
  else
    return new typename TopicTraits<T>::PubSubType();
}

inline void ApplyMinDepth(eprosima::fastdds::dds::HistoryQosPolicy& h, int32_t min_depth) {
  if (h.kind == eprosima::fastdds::dds::KEEP_LAST_HISTORY_QOS && h.depth < min_depth)
    h.depth = min_depth;
}

template <class T>
class Writer {
 public:
  explicit Writer(Participant& p, const EndpointOptions& o = {}) {
    const std::string topic_name = o.topic.empty() ? TopicTraits<T>::kName : o.topic;
    const std::string profile = o.profile.empty() ? TopicTraits<T>::kName : o.profile;
    auto* topic = p.topic(topic_name, NewTypeSupport<T>(topic_name));
    std::string partition = o.partition;
    if (partition.empty() && TopicTraits<T>::kPerNode)
      partition = NodePartition(p.options().node_id);
    publisher_ = p.publisher(partition);
    eprosima::fastdds::dds::DataWriterQos qos;
    if (publisher_->get_datawriter_qos_from_profile(profile, qos) ==
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      ApplyMinDepth(qos.history(), o.min_depth);
      WidenResourceLimits(qos.resource_limits(), qos.history());
      writer_ = publisher_->create_datawriter(topic, qos);
    }
    if (!writer_)
      throw std::runtime_error("cannot create a DDS writer for '" + topic_name +
                               "' with profile '" + profile +
                               "' (profile missing from the QoS file?)");
  }
  ~Writer() {
    if (writer_) publisher_->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Publishes one sample; false when the middleware refused it (the caller counts it).
  bool Write(const T& sample) { return writer_->write(const_cast<T*>(&sample)); }
  /// Number of matched readers.
  int Matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }
  eprosima::fastdds::dds::DataWriter* get() const { return writer_; }

 private:
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

template <class T>
class Reader {
 public:
  using SampleInfo = eprosima::fastdds::dds::SampleInfo;

  explicit Reader(Participant& p, const EndpointOptions& o = {}) : participant_(&p) {
    const std::string topic_name = o.topic.empty() ? TopicTraits<T>::kName : o.topic;
    const std::string profile = o.profile.empty() ? TopicTraits<T>::kName : o.profile;
    auto* topic = p.topic(topic_name, NewTypeSupport<T>(topic_name));
    std::string partition = o.partition;
    if (partition.empty() && TopicTraits<T>::kPerNode) partition = kAllNodesPartition;
    subscriber_ = p.subscriber(partition);
    eprosima::fastdds::dds::DataReaderQos qos;
    if (subscriber_->get_datareader_qos_from_profile(profile, qos) ==
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      ApplyMinDepth(qos.history(), o.min_depth);
      WidenResourceLimits(qos.resource_limits(), qos.history());
      reader_ = subscriber_->create_datareader(topic, qos);
    }
    if (!reader_)
      throw std::runtime_error("cannot create a DDS reader for '" + topic_name +
                               "' with profile '" + profile +
                               "' (profile missing from the QoS file?)");
    reader_->get_statuscondition().set_enabled_statuses(
        eprosima::fastdds::dds::StatusMask::data_available());
  }
  ~Reader() {
    if (reader_) {
      reader_->set_listener(nullptr);
      subscriber_->delete_datareader(reader_);
    }
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Takes the next valid sample without blocking; false when there is none.
  bool Take(T& out, SampleInfo* info = nullptr) {
    SampleInfo si;
    while (reader_->take_next_sample(&out, &si) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (si.valid_data) {
        if (info) *info = si;
        return true;
      }
    }
    return false;
  }
  /// Takes every available valid sample, calling f(const T&, const SampleInfo&); returns the count.
  template <class F>
  size_t TakeAll(F&& f, size_t max = static_cast<size_t>(-1)) {
    size_t n = 0;
    SampleInfo si;
    while (n < max && reader_->take_next_sample(&scratch_, &si) ==
                          eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!si.valid_data) continue;
      f(static_cast<const T&>(scratch_), static_cast<const SampleInfo&>(si));
      ++n;
    }
    return n;
  }
  /// The node the sample's writer speaks for (Participant::WriterNode): per-vehicle topics bind
  /// the payload's vehicle id to it.
  uint32_t WriterNode(const SampleInfo& info) const {
    return participant_->WriterNode(info.sample_identity.writer_guid());
  }
  /// Triggers while data is available (for a WaitSet / Loop).
  eprosima::fastdds::dds::Condition& data_condition() { return reader_->get_statuscondition(); }

  /// Listener style: `on_data` runs on a middleware thread whenever data arrives. Keep it short
  /// (hand samples to the service loop); estimator code never runs there.
  void SetListener(std::function<void(Reader&)> on_data) {
    listener_.owner = this;
    listener_.callback = std::move(on_data);
    reader_->set_listener(listener_.callback ? &listener_ : nullptr,
                          eprosima::fastdds::dds::StatusMask::data_available());
  }
  /// Number of matched writers.
  int Matched() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus s;
    reader_->get_subscription_matched_status(s);
    return s.current_count;
  }
  eprosima::fastdds::dds::DataReader* get() const { return reader_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataReaderListener {
    Reader* owner = nullptr;
    std::function<void(Reader&)> callback;
    void on_data_available(eprosima::fastdds::dds::DataReader*) override {
      if (callback) callback(*owner);
    }
  };
  Participant* participant_;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  Listener listener_;
  T scratch_{};
};

}  // namespace meshsense::dds
