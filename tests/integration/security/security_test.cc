// DDS Security with the mission PKI of deploy/security/make-pki, real processes.

#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/process.h"

namespace meshsense::testing {
namespace {

std::string Probe() { return BinDir() + "/meshsense-secprobe"; }

class Security : public ::testing::Test {
 protected:
  // A fresh PKI per test (a failure here fails the test; a failing SetUpTestSuite would be
  // reported as skipped).
  void SetUp() override {
    pki_ = MakeTempDir("pki") + "/mission";
    rogue_ = MakeTempDir("rogue") + "/other";
    const std::string tool = SourceDir() + "/deploy/security/make-pki";
    ASSERT_EQ(std::system((tool + " init " + pki_ + " --nodes '0 1 2 3' >/dev/null").c_str()), 0);
    ASSERT_EQ(std::system((tool + " node " + pki_ + " 4 --expired >/dev/null").c_str()), 0);
    ASSERT_EQ(std::system((tool + " init " + rogue_ + " --nodes '0 1' >/dev/null").c_str()), 0);
  }
  // Runs a publisher and a receiver together; returns {publisher exit, receiver exit}.
  static std::pair<int, int> Exchange(std::vector<std::string> pub, std::vector<std::string> rx,
                                      double rx_timeout = 8) {
    pub.insert(pub.begin(), Probe());
    rx.insert(rx.begin(), Probe());
    pub.insert(pub.end(), {"--mode", "publish", "--timeout", std::to_string(rx_timeout + 2)});
    rx.insert(rx.end(), {"--mode", "receive", "--timeout", std::to_string(rx_timeout)});
    Process receiver(rx);
    Process publisher(pub);
    auto r = receiver.Wait(rx_timeout + 30);
    publisher.Signal(SIGKILL);
    auto p = publisher.Wait(10);
    return {p.value_or(-1) == 128 + SIGKILL ? 0 : p.value_or(-1), r.value_or(-1)};
  }
  std::string pki_, rogue_;
};

TEST_F(Security, SecuredParticipantsExchangeData) {
  auto [p, r] = Exchange({"--node-id", "1", "--pki", pki_, "--vehicle", "1"},
                         {"--node-id", "0", "--pki", pki_, "--expect-node", "1"}, 20);
  EXPECT_EQ(p, 0);
  EXPECT_EQ(r, 0) << "ground station did not receive aircraft 1's VehicleState";
  auto [p2, r2] = Exchange(
      {"--node-id", "0", "--pki", pki_, "--topic", "TargetEstimate", "--vehicle", "5"},
      {"--node-id", "2", "--pki", pki_, "--topic", "TargetEstimate", "--expect-node", "0"}, 20);
  EXPECT_EQ(r2, 0) << "aircraft 2 did not receive the ground station's estimate";
}

TEST_F(Security, ParticipantsOutsideTheMissionCaGetNothingAndAreNotHeard) {
  // A participant with certificates of another CA listens to aircraft 1: nothing.
  auto [p, r] = Exchange({"--node-id", "1", "--pki", pki_, "--vehicle", "1"},
                         {"--node-id", "1", "--pki", rogue_, "--expect-node", "1"});
  EXPECT_EQ(r, 3);
  // An unsecured participant listens: nothing.
  auto [p2, r2] = Exchange({"--node-id", "1", "--pki", pki_, "--vehicle", "1"},
                           {"--node-id", "9", "--expect-node", "1"});
  EXPECT_EQ(r2, 3);
  // The foreign participant publishes an estimate (as a "ground station"): the mission never takes
  // it.
  auto [p3, r3] = Exchange(
      {"--node-id", "0", "--pki", rogue_, "--topic", "TargetEstimate", "--vehicle", "1"},
      {"--node-id", "2", "--pki", pki_, "--topic", "TargetEstimate", "--expect-node", "0"});
  EXPECT_EQ(r3, 3);
  // Nor does an unsecured one.
  auto [p4, r4] = Exchange(
      {"--node-id", "0", "--topic", "TargetEstimate", "--vehicle", "1"},
      {"--node-id", "2", "--pki", pki_, "--topic", "TargetEstimate", "--expect-node", "0"});
  EXPECT_EQ(r4, 3);
}

TEST_F(Security, AircraftTwoCannotPublishForAircraftOne) {
  // Control: aircraft 2's plan in its own partition arrives.
  auto [p0, r0] =
      Exchange({"--node-id", "2", "--pki", pki_, "--topic", "Plan", "--vehicle", "2"},
               {"--node-id", "0", "--pki", pki_, "--topic", "Plan", "--expect-node", "2"}, 20);
  ASSERT_EQ(r0, 0);
  // Aircraft 2's certificate writing into aircraft 1's partition: refused, nothing arrives.
  for (const char* topic : {"Plan", "VehicleState"}) {
    SCOPED_TRACE(topic);
    auto [p, r] = Exchange(
        {"--node-id", "2", "--pki", pki_, "--topic", topic, "--vehicle", "1", "--partition", "n1"},
        {"--node-id", "0", "--pki", pki_, "--topic", topic, "--expect-node", "2"});
    EXPECT_EQ(p, 4) << "the writer should be refused by access control";
    EXPECT_EQ(r, 3);
  }
  // An aircraft may not publish estimates at all.
  auto [p2, r2] = Exchange(
      {"--node-id", "1", "--pki", pki_, "--topic", "TargetEstimate", "--vehicle", "1"},
      {"--node-id", "0", "--pki", pki_, "--topic", "TargetEstimate", "--expect-node", "1"});
  EXPECT_EQ(p2, 4);
  EXPECT_EQ(r2, 3);
}

TEST_F(Security, ExpiredCertificateIsRefused) {
  auto [p, r] = Exchange({"--node-id", "4", "--pki", pki_, "--vehicle", "4"},
                         {"--node-id", "0", "--pki", pki_, "--expect-node", "4"});
  EXPECT_EQ(r, 3);
}

TEST_F(Security, RevokedCertificateIsRefused) {
  auto [p0, r0] = Exchange({"--node-id", "3", "--pki", pki_, "--vehicle", "3"},
                           {"--node-id", "0", "--pki", pki_, "--expect-node", "3"}, 20);
  ASSERT_EQ(r0, 0) << "control: node 3 before revocation";
  ASSERT_EQ(
      std::system(
          (SourceDir() + "/deploy/security/make-pki revoke " + pki_ + " 3 >/dev/null").c_str()),
      0);
  auto [p, r] = Exchange({"--node-id", "3", "--pki", pki_, "--vehicle", "3", "--no-crl"},
                         {"--node-id", "0", "--pki", pki_, "--expect-node", "3"});
  EXPECT_EQ(r, 3);
}

}  // namespace
}  // namespace meshsense::testing
