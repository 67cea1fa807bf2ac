// meshsense-topic-probe: publishes (--publish) or receives and checks (--receive) one sample of
// every topic type, filled with known values in every field. The receiver exits 0 once it has seen
// every type intact, 1 on a mismatch or after --timeout seconds.

#include <unistd.h>

#include <cstdio>
#include <set>
#include <string>

#include <CLI/CLI.hpp>

#include "common/dds/endpoint.h"
#include "common/util/clock.h"
#include "sample_fill.h"
#include "topic_names.h"

namespace meshsense {
namespace {

template <class T>
struct Probe {
  std::unique_ptr<dds::Writer<T>> w;
  std::unique_ptr<dds::Reader<T>> r;
  T expected;
  Probe(dds::Participant& p, const std::string& suffix, bool publish) {
    testing::Fill(expected);
    auto o = dds::EndpointOptions::Topic(std::string(dds::TopicTraits<T>::kName) + suffix);
    o.profile = dds::TopicTraits<T>::kName;
    if (publish)
      w = std::make_unique<dds::Writer<T>>(p, o);
    else
      r = std::make_unique<dds::Reader<T>>(p, o);
  }
  void Publish() { w->Write(expected); }
  // 1: received intact, -1: received corrupted, 0: nothing yet
  int Check() {
    T got;
    int result = 0;
    while (r->Take(got)) result = (got == expected) ? 1 : -1;
    return result;
  }
};

}  // namespace

int ProbeMain(int argc, char** argv) {
  CLI::App app{"publish or check one sample of every topic type", "meshsense-topic-probe"};
  bool publish = false, receive = false, udp = false;
  double timeout = 30;
  std::string suffix;
  app.add_flag("--publish", publish);
  app.add_flag("--receive", receive);
  bool shm_only = false;
  app.add_flag("--udp-only", udp, "no shared memory");
  app.add_flag("--shm-only", shm_only, "shared memory only (discovery and data)");
  app.add_option("--suffix", suffix, "topic name suffix (isolates concurrent runs)");
  app.add_option("--timeout", timeout);
  CLI11_PARSE(app, argc, argv);
  if (publish == receive) {
    std::fprintf(stderr, "give exactly one of --publish, --receive\n");
    return 2;
  }
  dds::DdsOptions o;
  o.shm = !udp;
  o.udp = !shm_only;
  dds::Participant p(o);
  Probe<msg::VehicleState> a(p, suffix, publish);
  Probe<msg::Plan> b(p, suffix, publish);
  Probe<msg::RssiMeasurement> c(p, suffix, publish);
  Probe<msg::BearingMeasurement> d(p, suffix, publish);
  Probe<msg::BackfillRequest> e(p, suffix, publish);
  Probe<msg::MeasurementBatch> f(p, suffix, publish);
  Probe<msg::TargetEstimate> g(p, suffix, publish);
  Probe<msg::Heartbeat> h(p, suffix, publish);
  Probe<msg::LinkStatus> i(p, suffix, publish);
  Probe<msg::LinkModel> j(p, suffix, publish);
  Probe<msg::ServiceHealth> k(p, suffix, publish);
  Probe<msg::SimClock> l(p, suffix, publish);
  Probe<msg::DeliveryReport> m(p, suffix, publish);
  const int64_t deadline = SteadyNowNs() + static_cast<int64_t>(timeout * 1e9);
  const auto& names = testing::kTopicTypes;
  std::set<int> ok;
  while (SteadyNowNs() < deadline) {
    if (publish) {
      a.Publish();
      b.Publish();
      c.Publish();
      d.Publish();
      e.Publish();
      f.Publish();
      g.Publish();
      h.Publish();
      i.Publish();
      j.Publish();
      k.Publish();
      l.Publish();
      m.Publish();
    } else {
      int r[] = {a.Check(), b.Check(), c.Check(), d.Check(), e.Check(), f.Check(), g.Check(),
                 h.Check(), i.Check(), j.Check(), k.Check(), l.Check(), m.Check()};
      for (int n = 0; n < testing::kTopicCount; ++n) {
        if (r[n] < 0) {
          std::printf("%s: received with a field changed\n", names[n]);
          return 1;
        }
        if (r[n] > 0 && ok.insert(n).second) std::printf("%s intact\n", names[n]);
      }
      if (ok.size() == static_cast<size_t>(testing::kTopicCount)) return 0;
    }
    usleep(20'000);
  }
  if (receive) {
    for (int n = 0; n < testing::kTopicCount; ++n)
      if (!ok.count(n)) std::printf("%s never arrived\n", names[n]);
    return 1;
  }
  return 0;
}

}  // namespace meshsense

int main(int argc, char** argv) { return meshsense::ProbeMain(argc, argv); }
