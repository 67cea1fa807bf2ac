#include "latency.h"

#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>

#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/util/clock.h"

namespace meshsense::ping {

namespace fdds = eprosima::fastdds::dds;
using msg::VehicleState;

namespace {

dds::DdsOptions Options(const Endpoints& e, const char* name) {
  dds::DdsOptions o;
  o.shm = e.shm;
  o.udp = e.udp;
  o.name = name;
  return o;
}

bool WaitMatched(const std::function<bool()>& matched, double timeout_s) {
  const int64_t deadline = SteadyNowNs() + static_cast<int64_t>(timeout_s * 1e9);
  while (!matched()) {
    if (SteadyNowNs() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// --- plain Fast DDS, written as its own examples do ------------------------------------------
struct RawEntities {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  fdds::DataWriter* writer = nullptr;
  fdds::DataReader* reader = nullptr;

  RawEntities(const Endpoints& e, const std::string& write_topic, const std::string& read_topic) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    participant = factory->create_participant(0, dds::MakeParticipantQos(Options(e, "ping-raw")));
    if (!participant) throw std::runtime_error("raw: create_participant failed");
    fdds::TypeSupport type(new msg::VehicleStatePubSubType());
    type.register_type(participant);
    auto* wt =
        participant->create_topic(write_topic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* rt = participant->create_topic(read_topic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    publisher = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    writer = publisher->create_datawriter_with_profile(wt, "VehicleState");
    reader = subscriber->create_datareader_with_profile(rt, "VehicleState");
    if (!writer || !reader) throw std::runtime_error("raw: endpoint creation failed");
  }
  ~RawEntities() {
    reader->set_listener(nullptr);
    participant->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
  bool Matched() const {
    fdds::PublicationMatchedStatus p;
    fdds::SubscriptionMatchedStatus s;
    writer->get_publication_matched_status(p);
    reader->get_subscription_matched_status(s);
    return p.current_count > 0 && s.current_count > 0;
  }
};

// Listener that hands the newest sample and its arrival time to a waiting thread.
class Mailbox {
 public:
  void Put(const VehicleState& s, int64_t at_ns) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      sample_ = s;
      at_ns_ = at_ns;
      full_ = true;
    }
    cv_.notify_one();
  }
  bool Get(VehicleState& s, int64_t& at_ns, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return full_; }))
      return false;
    s = sample_;
    at_ns = at_ns_;
    full_ = false;
    return true;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  VehicleState sample_;
  int64_t at_ns_ = 0;
  bool full_ = false;
};

// A WaitSet woken by a raw reader's data_available, attached for the object's lifetime.
class RawDataWait {
 public:
  explicit RawDataWait(fdds::DataReader* reader) : cond_(reader->get_statuscondition()) {
    cond_.set_enabled_statuses(fdds::StatusMask::data_available());
    ws_.attach_condition(cond_);
  }
  ~RawDataWait() { ws_.detach_condition(cond_); }
  /// True when data arrived within the timeout.
  bool Wait(int32_t timeout_ms) {
    return ws_.wait(active_, eprosima::fastrtps::Duration_t(0, timeout_ms * 1'000'000u)) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

 private:
  fdds::StatusCondition& cond_;
  fdds::WaitSet ws_;
  fdds::ConditionSeq active_;
};

struct RawListener : fdds::DataReaderListener {
  std::function<void(fdds::DataReader*)> f;
  void on_data_available(fdds::DataReader* r) override { f(r); }
};

}  // namespace

int RunEcho(Layer layer, Style style, const Endpoints& e, uint64_t stop_after, double idle_s) {
  uint64_t answered = 0;
  int64_t last_ns = SteadyNowNs();
  auto idle = [&] { return static_cast<double>(SteadyNowNs() - last_ns) * 1e-9 > idle_s; };
  if (layer == Layer::kOurs) {
    dds::Participant p(Options(e, "ping-echo"));
    dds::Writer<VehicleState> w(p, dds::EndpointOptions::Topic(e.reply_topic));
    dds::Reader<VehicleState> r(p, dds::EndpointOptions::Topic(e.request_topic));
    if (style == Style::kWaitSet) {
      dds::Loop loop;
      loop.OnData(r, [&](const VehicleState& s, const auto&) {
        w.Write(s);
        last_ns = SteadyNowNs();
        if (++answered >= stop_after) loop.Stop();
      });
      SystemClock clock;
      loop.Every(clock, 0.2, [&] {
        if (idle()) loop.Stop();
      });
      loop.Run();
    } else {
      std::atomic<uint64_t> n{0};
      std::atomic<int64_t> last{SteadyNowNs()};
      r.SetListener([&](dds::Reader<VehicleState>& rr) {
        VehicleState s;
        while (rr.Take(s)) {
          w.Write(s);
          n.fetch_add(1);
          last.store(SteadyNowNs());
        }
      });
      while (n.load() < stop_after &&
             static_cast<double>(SteadyNowNs() - last.load()) * 1e-9 < idle_s)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      r.SetListener(nullptr);
    }
    return 0;
  }
  RawEntities raw(e, e.reply_topic, e.request_topic);
  VehicleState s;
  fdds::SampleInfo info;
  if (style == Style::kWaitSet) {
    RawDataWait wait(raw.reader);
    while (answered < stop_after && !idle()) {
      if (!wait.Wait(200)) continue;
      while (raw.reader->take_next_sample(&s, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        raw.writer->write(&s);
        last_ns = SteadyNowNs();
        ++answered;
      }
    }
  } else {
    std::atomic<uint64_t> n{0};
    std::atomic<int64_t> last{SteadyNowNs()};
    RawListener listener;
    listener.f = [&](fdds::DataReader* r) {
      VehicleState x;
      fdds::SampleInfo i;
      while (r->take_next_sample(&x, &i) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!i.valid_data) continue;
        raw.writer->write(&x);
        n.fetch_add(1);
        last.store(SteadyNowNs());
      }
    };
    raw.reader->set_listener(&listener, fdds::StatusMask::data_available());
    while (n.load() < stop_after &&
           static_cast<double>(SteadyNowNs() - last.load()) * 1e-9 < idle_s)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    raw.reader->set_listener(nullptr);
  }
  return 0;
}

namespace {

// `total` round trips, one at a time: send(i) writes request i, await(i, &at) waits for its reply
// and says when it arrived. The first `warmup` are not counted.
template <class Send, class Await>
void RoundTrips(uint64_t total, uint64_t warmup, const Send& send, const Await& await,
                RoundTripResult* result) {
  for (uint64_t i = 0; i < total; ++i) {
    const int64_t t0 = SteadyNowNs();
    send(i);
    int64_t at = 0;
    const bool got = await(i, &at);
    if (i < warmup) continue;
    if (got)
      result->one_way_us.push_back(static_cast<double>(at - t0) * 1e-3 / 2.0);
    else
      ++result->lost;
  }
}

// Waits for reply i from a listener's mailbox.
bool FromMailbox(Mailbox& box, uint64_t i, int64_t* at, double timeout_s) {
  VehicleState rep;
  bool got = false;
  while (!got && box.Get(rep, *at, timeout_s)) got = rep.stamp_ns() == static_cast<int64_t>(i);
  return got;
}

}  // namespace

RoundTripResult RunDriver(Layer layer, Style style, const Endpoints& e, uint64_t samples,
                          uint64_t warmup) {
  RoundTripResult result;
  result.one_way_us.reserve(samples);
  VehicleState req;
  req.vehicle_id(1);
  req.node_id(1);
  req.x_m(100.0);
  req.y_m(-50.0);
  req.z_m(100.0);
  req.speed_mps(18.0);
  const uint64_t total = samples + warmup;
  constexpr double kTimeoutS = 0.5;
  const auto is = [](const VehicleState& rep, uint64_t i) {
    return rep.stamp_ns() == static_cast<int64_t>(i);
  };

  if (layer == Layer::kOurs) {
    dds::Participant p(Options(e, "ping-driver"));
    dds::Writer<VehicleState> w(p, dds::EndpointOptions::Topic(e.request_topic));
    dds::Reader<VehicleState> r(p, dds::EndpointOptions::Topic(e.reply_topic));
    if (!WaitMatched([&] { return w.Matched() > 0 && r.Matched() > 0; }, 20))
      throw std::runtime_error("ping: the echo process never matched");
    const auto send = [&](uint64_t i) {
      req.stamp_ns(static_cast<int64_t>(i));
      w.Write(req);
    };
    if (style == Style::kWaitSet) {
      dds::Waiter waiter(r.data_condition());
      RoundTrips(
          total, warmup, send,
          [&](uint64_t i, int64_t* at) {
            VehicleState rep;
            bool got = false;
            while (!got && waiter.Wait(kTimeoutS))
              while (r.Take(rep)) got = got || is(rep, i);
            *at = SteadyNowNs();
            return got;
          },
          &result);
    } else {
      Mailbox box;
      r.SetListener([&](dds::Reader<VehicleState>& rr) {
        VehicleState s;
        while (rr.Take(s)) box.Put(s, SteadyNowNs());
      });
      RoundTrips(
          total, warmup, send,
          [&](uint64_t i, int64_t* at) { return FromMailbox(box, i, at, kTimeoutS); }, &result);
      r.SetListener(nullptr);
    }
    return result;
  }

  RawEntities raw(e, e.request_topic, e.reply_topic);
  if (!WaitMatched([&] { return raw.Matched(); }, 20))
    throw std::runtime_error("ping: the echo process never matched");
  const auto send = [&](uint64_t i) {
    req.stamp_ns(static_cast<int64_t>(i));
    raw.writer->write(&req);
  };
  if (style == Style::kWaitSet) {
    RawDataWait wait(raw.reader);
    RoundTrips(
        total, warmup, send,
        [&](uint64_t i, int64_t* at) {
          VehicleState rep;
          fdds::SampleInfo info;
          bool got = false;
          while (!got && wait.Wait(500)) {
            while (raw.reader->take_next_sample(&rep, &info) ==
                   eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
              got = got || (info.valid_data && is(rep, i));
          }
          *at = SteadyNowNs();
          return got;
        },
        &result);
  } else {
    Mailbox box;
    RawListener listener;
    listener.f = [&](fdds::DataReader* r) {
      VehicleState x;
      fdds::SampleInfo si;
      while (r->take_next_sample(&x, &si) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        if (si.valid_data) box.Put(x, SteadyNowNs());
    };
    raw.reader->set_listener(&listener, fdds::StatusMask::data_available());
    RoundTrips(
        total, warmup, send,
        [&](uint64_t i, int64_t* at) { return FromMailbox(box, i, at, kTimeoutS); }, &result);
    raw.reader->set_listener(nullptr);
  }
  return result;
}

}  // namespace meshsense::ping
