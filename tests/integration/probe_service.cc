// meshsense-probe: the smallest service on the skeleton (a Heartbeat at a configured rate), so the
// skeleton's contract is tested on its own: config validation, signals, health, sd_notify.

#include "common/dds/endpoint.h"
#include "common/service/service.h"

namespace meshsense {
namespace {

class ProbeNode final : public Node {
 public:
  explicit ProbeNode(Service& s) : writer_(s.participant()) {
    const double rate = s.section().GetInRange<double>("rate_hz", 1.0, 0.1, 100.0);
    s.section().Require<std::string>("label");
    s.loop().Every(s.clock(), 1.0 / rate, [this, &s] {
      msg::Heartbeat h;
      h.node_id(s.node_id());
      h.seq(++seq_);
      h.stamp_ns(s.clock().NowNs());
      writer_.Write(h);
      s.health().Counter("heartbeats").fetch_add(1);
    });
  }

 private:
  dds::Writer<msg::Heartbeat> writer_;
  uint32_t seq_ = 0;
};

}  // namespace
}  // namespace meshsense

int main(int argc, char** argv) {
  return meshsense::ServiceMain(
      argc, argv, {"probe", "skeleton probe: heartbeats at probe.rate_hz", {}, true},
      [](meshsense::Service& s) { return std::make_unique<meshsense::ProbeNode>(s); });
}
