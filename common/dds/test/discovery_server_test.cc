// Discovery through a primary and a backup Discovery Server (docs/deployment.md "Discovery
// Server"), on loopback: clients find each other through the servers; with the primary gone,
// data keeps flowing and a newcomer is found through the backup; the restarted primary learns
// every participant again.
#include <unistd.h>

#include <chrono>
#include <functional>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "common/dds/endpoint.h"
#include "common/dds/participant.h"
#include "common/dds/topics.h"

namespace meshsense::dds {
namespace {

std::string QosFile() { return std::string(MESHSENSE_SOURCE_DIR) + "/deploy/qos/meshsense.xml"; }

// Polls `done` until it holds or `timeout_s` passes (discovery has no event to wait on here).
bool Eventually(const std::function<bool()>& done, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

struct Servers {
  uint32_t domain = 150 + static_cast<uint32_t>(getpid() % 50);
  uint16_t port0 = static_cast<uint16_t>(30000 + (getpid() % 10000) * 2);
  uint16_t port1 = static_cast<uint16_t>(port0 + 1);
  std::string primary = "127.0.0.1:" + std::to_string(port0);
  std::string backup = "127.0.0.1:" + std::to_string(port1);

  DdsOptions Client(uint32_t node) const {
    DdsOptions o;
    o.profiles_file = QosFile();
    o.domain_id = domain;
    o.node_id = node;
    o.shm = false;
    o.interfaces = {"127.0.0.1"};
    o.discovery_server = primary;
    o.discovery_server_backup = backup;
    return o;
  }
  DdsOptions Server(int id) const {
    DdsOptions o = Client(0);
    o.discovery_server_id = id;
    o.discovery_server_port = id == 0 ? port0 : port1;
    return o;
  }
};

bool Delivered(Writer<msg::Heartbeat>& w, Reader<msg::Heartbeat>& r, uint32_t seq) {
  msg::Heartbeat h;
  h.node_id(1);
  h.seq(seq);
  w.Write(h);
  msg::Heartbeat got;
  bool seen = false;
  while (r.Take(got)) seen = seen || got.seq() == seq;
  return seen;
}

TEST(DiscoveryServer, ClientsFindEachOtherThroughTheBackupWhileThePrimaryIsDown) {
  const Servers s;
  auto primary = std::make_unique<Participant>(s.Server(0));
  Participant backup(s.Server(1));
  Participant a(s.Client(1)), b(s.Client(2));
  Writer<msg::Heartbeat> w(a);
  Reader<msg::Heartbeat> rb(b);
  ASSERT_TRUE(Eventually([&] { return rb.Matched() == 1 && w.Matched() == 1; }, 20))
      << "the clients did not match through the servers";
  uint32_t seq = 1;
  ASSERT_TRUE(Eventually([&] { return Delivered(w, rb, ++seq); }, 10));
  // Each server knows the other and both clients.
  EXPECT_TRUE(
      Eventually([&] { return primary->Participants() >= 3 && backup.Participants() >= 3; }, 20))
      << primary->Participants() << " / " << backup.Participants();

  primary.reset();  // the primary is lost
  EXPECT_TRUE(Eventually([&] { return Delivered(w, rb, ++seq); }, 10))
      << "data stopped when the primary went";
  Participant c(s.Client(3));  // a newcomer while the primary is down
  Reader<msg::Heartbeat> rc(c);
  const auto tc = std::chrono::steady_clock::now();
  ASSERT_TRUE(Eventually([&] { return rc.Matched() == 1 && w.Matched() == 2; }, 30))
      << "a client started while the primary was down was not found through the backup ("
      << rc.Matched() << " writer, " << w.Matched() << " readers matched)";
  std::printf("newcomer matched through the backup after %.2f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - tc).count());
  EXPECT_TRUE(Eventually([&] { return Delivered(w, rc, ++seq); }, 10));
  EXPECT_EQ(rb.Matched(), 1);

  // The primary restarts and learns the participants again (clients ping a server they lost).
  const auto t0 = std::chrono::steady_clock::now();
  primary = std::make_unique<Participant>(s.Server(0));
  ASSERT_TRUE(Eventually([&] { return primary->Participants() >= 4; }, 30))
      << "the restarted primary knows " << primary->Participants() << " of 4 participants";
  const double reconnect_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RecordProperty("primary_reconnect_s", std::to_string(reconnect_s));
  std::printf("restarted primary knew all 4 participants after %.2f s\n", reconnect_s);
  EXPECT_TRUE(Eventually([&] { return Delivered(w, rb, ++seq); }, 10));
}

TEST(DiscoveryServer, AServerNeedsTheAddressItListensOn) {
  DdsOptions o;
  o.profiles_file = QosFile();
  o.discovery_server_id = 0;
  // Without interfaces FromConfig refuses it; built by hand, the QoS has nowhere to listen.
  EXPECT_THROW(MakeParticipantQos(o), std::exception);
}

}  // namespace
}  // namespace meshsense::dds
