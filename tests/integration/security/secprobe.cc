// meshsense-secprobe: one DDS Security participant for the security tests. It publishes one topic
// (optionally into a partition it may not own) or receives one topic and reports what it saw.
// Exit codes: 0 done (receiver: got a sample from --expect-node), 3 nothing received in time,
// 4 the writer was refused, 5 the participant was refused.

#include <unistd.h>

#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>
#include <fastdds/dds/log/Log.hpp>

#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "common/util/clock.h"

namespace meshsense {
namespace {

dds::DdsOptions Secure(uint32_t node, const std::string& pki, const std::string& as, bool crl) {
  dds::DdsOptions o;
  o.node_id = node;
  if (pki.empty()) return o;
  const std::string me = pki + "/node-" + (as.empty() ? std::to_string(node) : as);
  o.security_ca = pki + "/ca.pem";
  o.security_cert = me + "/cert.pem";
  o.security_key = me + "/key.pem";
  o.security_governance = pki + "/governance.p7s";
  o.security_permissions = me + "/permissions.p7s";
  if (crl) o.security_crl = pki + "/crl.pem";
  return o;
}

template <class T>
int Publish(dds::Participant& p, const std::string& partition, uint32_t node, uint32_t vehicle,
            double timeout) {
  auto opts = dds::EndpointOptions{};
  opts.partition = partition;
  std::unique_ptr<dds::Writer<T>> w;
  try {
    w = std::make_unique<dds::Writer<T>>(p, opts);
  } catch (const std::exception& e) {
    std::printf("writer refused: %s\n", e.what());
    return 4;
  }
  std::printf("writer created\n");
  std::fflush(stdout);
  T s;
  const int64_t end = SteadyNowNs() + static_cast<int64_t>(timeout * 1e9);
  while (SteadyNowNs() < end) {
    if constexpr (std::is_same_v<T, msg::TargetEstimate>) {
      s.emitter_id(vehicle);
      s.node_id(node);
    } else {
      s.vehicle_id(vehicle);
      s.node_id(node);
    }
    w->Write(s);
    usleep(50'000);
  }
  return 0;
}

template <class T>
int Receive(dds::Participant& p, uint32_t expect_node, double timeout) {
  dds::Reader<T> r(p);
  dds::Waiter waiter(r.data_condition());
  const int64_t end = SteadyNowNs() + static_cast<int64_t>(timeout * 1e9);
  T s;
  while (SteadyNowNs() < end) {
    if (!waiter.Wait(0.2)) continue;
    while (r.Take(s)) {
      if (s.node_id() == expect_node) {
        std::printf("received from node %u\n", s.node_id());
        return 0;
      }
    }
  }
  std::printf("nothing received from node %u\n", expect_node);
  return 3;
}

int Main(int argc, char** argv) {
  CLI::App app{"DDS Security probe", "meshsense-secprobe"};
  uint32_t node = 0, vehicle = 0, expect = 0;
  std::string pki, as, topic = "VehicleState", mode, partition;
  double timeout = 10;
  bool crl = true;
  app.add_option("--node-id", node);
  app.add_option("--pki", pki,
                 "mission PKI directory (deploy/security/make-pki); empty: no security");
  app.add_option("--as", as, "use node-<as>'s credentials (default: --node-id's)");
  app.add_option("--mode", mode)->check(CLI::IsMember({"publish", "receive"}))->required();
  app.add_option("--topic", topic)
      ->check(CLI::IsMember({"VehicleState", "Plan", "TargetEstimate"}));
  app.add_option("--vehicle", vehicle, "vehicle/emitter id in published samples");
  app.add_option("--partition", partition, "publish into this partition instead of the node's own");
  app.add_option("--expect-node", expect, "receiver: the node whose sample counts");
  app.add_option("--timeout", timeout);
  app.add_flag("!--no-crl", crl, "do not load the CRL");
  bool verbose = false;
  app.add_flag("--verbose", verbose, "Fast DDS log at Info (security diagnostics)");
  CLI11_PARSE(app, argc, argv);
  if (verbose)
    eprosima::fastdds::dds::Log::SetVerbosity(eprosima::fastdds::dds::Log::Kind::Warning);
  std::unique_ptr<dds::Participant> p;
  try {
    p = std::make_unique<dds::Participant>(Secure(node, pki, as, crl));
  } catch (const std::exception& e) {
    std::printf("participant refused: %s\n", e.what());
    return 5;
  }
  if (mode == "publish") {
    if (topic == "VehicleState")
      return Publish<msg::VehicleState>(*p, partition, node, vehicle, timeout);
    if (topic == "Plan") return Publish<msg::Plan>(*p, partition, node, vehicle, timeout);
    return Publish<msg::TargetEstimate>(*p, partition, node, vehicle, timeout);
  }
  if (topic == "VehicleState") return Receive<msg::VehicleState>(*p, expect, timeout);
  if (topic == "Plan") return Receive<msg::Plan>(*p, expect, timeout);
  return Receive<msg::TargetEstimate>(*p, expect, timeout);
}

}  // namespace
}  // namespace meshsense

int main(int argc, char** argv) { return meshsense::Main(argc, argv); }
