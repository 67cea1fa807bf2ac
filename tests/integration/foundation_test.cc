// Foundation integration tests: real processes over real DDS.

#include <signal.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/dds/endpoint.h"
#include "common/dds/loop.h"
#include "tests/integration/topic_names.h"
#include "tests/support/process.h"

namespace meshsense::testing {
namespace {

std::string Bin(const std::string& name) { return BinDir() + "/" + name; }

std::string WriteFile(const std::string& dir, const std::string& name, const std::string& text) {
  std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

void RoundTripAllTopics(bool udp_only) {
  const std::string suffix = "_" + std::to_string(getpid()) + (udp_only ? "_udp" : "_shm");
  std::vector<std::string> extra =
      udp_only ? std::vector<std::string>{"--udp-only"} : std::vector<std::string>{};
  std::vector<std::string> rx = {
      Bin("meshsense-topic-probe"), "--receive", "--suffix", suffix, "--timeout", "40"};
  std::vector<std::string> tx = {
      Bin("meshsense-topic-probe"), "--publish", "--suffix", suffix, "--timeout", "45"};
  rx.insert(rx.end(), extra.begin(), extra.end());
  tx.insert(tx.end(), extra.begin(), extra.end());
  Process receiver(rx);
  Process publisher(tx);
  auto rc = receiver.Wait(60);
  ASSERT_TRUE(rc.has_value()) << "receiver did not finish";
  EXPECT_EQ(*rc, 0) << receiver.Stdout() << receiver.Stderr();
  const std::string out = receiver.Stdout();
  for (const char* t : kTopicTypes)
    EXPECT_NE(out.find(std::string(t) + " intact"), std::string::npos) << t << "\n" << out;
}

TEST(Topics, EveryTypeArrivesIntactOverSharedMemory) { RoundTripAllTopics(false); }
TEST(Topics, EveryTypeArrivesIntactOverUdpOnly) { RoundTripAllTopics(true); }

// Every service binary that exists in this build; the probe always does. Services run with an
// empty config (every key has a default), so these cases reach the key they break.
std::vector<std::string> Services() {
  std::vector<std::string> out = {"probe"};
  for (const char* s : {"ingest", "fusion", "planner", "linkmon", "gateway", "sim"})
    if (std::filesystem::exists(Bin(std::string("meshsense-") + s))) out.push_back(s);
  return out;
}

TEST(Skeleton, BrokenConfigExitsNonZeroWithOneClearLine) {
  const std::string dir = MakeTempDir("badcfg");
  struct Case {
    std::string file, text, must_name;
  };
  const std::vector<Case> cases = {
      {"invalid.yaml", "node_id: 1\nnot: [valid yaml\n", "invalid YAML"},
      {"type.yaml", "node_id: 1\ndds:\n  domain_id: abc\n", "dds.domain_id"},
      {"unknown.yaml", "node_id: 1\nprobe:\n  label: x\ndds:\n  domian_id: 3\n", "dds.domian_id"},
      {"range.yaml", "node_id: 1\nhealth_period_s: 0\n", "health_period_s"},
  };
  for (const auto& service : Services()) {
    for (const auto& c : cases) {
      SCOPED_TRACE(service + " " + c.file);
      const std::string path = WriteFile(dir, c.file, c.text);
      Process p({Bin("meshsense-" + service), "--config", path});
      auto rc = p.Wait(20);
      ASSERT_TRUE(rc.has_value()) << "did not exit";
      EXPECT_NE(*rc, 0);
      const std::string err = p.Stderr();
      EXPECT_NE(err.find(path), std::string::npos) << err;
      EXPECT_NE(err.find(c.must_name), std::string::npos) << err;
      // One line: the message and its newline.
      EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    }
  }
}

TEST(Skeleton, MissingRequiredKeyNamesIt) {
  const std::string dir = MakeTempDir("reqcfg");
  const std::string path = WriteFile(dir, "probe.yaml", "node_id: 1\nprobe:\n  rate_hz: 5\n");
  Process p({Bin("meshsense-probe"), "--config", path});
  auto rc = p.Wait(20);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  EXPECT_NE(p.Stderr().find("key 'probe.label' is required but missing"), std::string::npos)
      << p.Stderr();
}

TEST(Skeleton, HelpAndVersion) {
  for (const auto& service : Services()) {
    SCOPED_TRACE(service);
    Process h({Bin("meshsense-" + service), "--help"});
    ASSERT_EQ(h.Wait(20), std::optional<int>(0));
    EXPECT_NE(h.Stdout().find("--config"), std::string::npos);
    EXPECT_NE(h.Stdout().find("--node-id"), std::string::npos);
    Process v({Bin("meshsense-" + service), "--version"});
    ASSERT_EQ(v.Wait(20), std::optional<int>(0));
    EXPECT_NE(v.Stdout().find("meshsense-" + service), std::string::npos);
  }
}

TEST(Skeleton, ReadyHealthWatchdogAndSigtermWithinTwoSeconds) {
  const std::string dir = MakeTempDir("probe");
  const std::string path = WriteFile(
      dir, "probe.yaml", "node_id: 7\nhealth_period_s: 0.2\nprobe:\n  rate_hz: 20\n  label: t\n");
  dds::Participant participant(dds::DdsOptions{});
  dds::Reader<msg::ServiceHealth> health(participant);
  NotifySocket notify;
  Process p({Bin("meshsense-probe"), "--config", path},
            {{"NOTIFY_SOCKET", notify.path()}, {"WATCHDOG_USEC", "400000"}});
  ASSERT_TRUE(notify.WaitFor("READY=1", 20)) << p.Stderr();
  ASSERT_TRUE(notify.WaitFor("WATCHDOG=1", 5));
  // ServiceHealth with the probe's counter, from node 7.
  dds::Waiter waiter(health.data_condition());
  bool seen = false;
  const double deadline = NowS() + 20;
  while (!seen && NowS() < deadline && waiter.Wait(1.0)) {
    msg::ServiceHealth h;
    while (health.Take(h)) {
      if (h.node_id() != 7 || h.service() != "probe") continue;
      EXPECT_EQ(h.state(), msg::STATE_OK);
      EXPECT_GT(h.rss_bytes(), 0u);
      for (const auto& c : h.counters())
        if (c.name() == "heartbeats" && c.value() > 0) seen = true;
    }
  }
  EXPECT_TRUE(seen) << "no ServiceHealth with counters from the probe";
  const double t0 = NowS();
  p.Signal(SIGTERM);
  auto rc = p.Wait(2.0);
  const double took = NowS() - t0;
  ASSERT_TRUE(rc.has_value()) << "still running 2 s after SIGTERM";
  EXPECT_EQ(*rc, 0) << p.Stderr();
  EXPECT_LT(took, 2.0);
  EXPECT_TRUE(notify.WaitFor("STOPPING=1", 0.5));
}

TEST(Skeleton, SigintStopsToo) {
  const std::string dir = MakeTempDir("probe");
  const std::string path = WriteFile(dir, "probe.yaml", "probe:\n  label: t\n");
  NotifySocket notify;
  Process p({Bin("meshsense-probe"), "--config", path, "--node-id", "3"},
            {{"NOTIFY_SOCKET", notify.path()}});
  ASSERT_TRUE(notify.WaitFor("READY=1", 20)) << p.Stderr();
  p.Signal(SIGINT);
  EXPECT_EQ(p.Wait(2.0), std::optional<int>(0));
}

}  // namespace
}  // namespace meshsense::testing
