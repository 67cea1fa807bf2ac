// The emulated mesh: namespaces on a bridge pass traffic, drops follow the configured
// probabilities, a cut node neither sends nor receives anything, and packets are forwarded hop by
// hop along the routes, each hop dropping on its own. Real packets (ping) between the namespaces;
// skipped when this process may not create namespaces.

#include "common/netns/mesh.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include "common/netns/command.h"

namespace meshsense::netns {
namespace {

bool CanCreateNamespaces() {
  return geteuid() == 0 && RunCommand({"ip", "netns", "list"}).exit_code == 0;
}

std::string Tag() { return "ms" + std::to_string(getpid()); }
int Subnet() { return static_cast<int>(getpid() % 400) + 50; }

struct PingResult {
  int received = 0;
  int ttl = -1;  ///< of the last reply
};

PingResult PingTtl(const Mesh& m, uint32_t from, uint32_t to, int count) {
  auto argv = m.Exec(from);
  for (const char* a : {"ping", "-n", "-i", "0.002", "-W", "1", "-c"}) argv.push_back(a);
  argv.push_back(std::to_string(count));
  argv.push_back(m.node(to).ip);
  const auto r = RunCommand(argv);
  PingResult p;
  // "N packets transmitted, M received"
  const auto pos = r.output.find(" received");
  if (pos == std::string::npos) return p;
  auto start = r.output.rfind(',', pos);
  p.received = std::stoi(r.output.substr(start + 1, pos - start - 1));
  const auto t = r.output.rfind("ttl=");
  if (t != std::string::npos) p.ttl = std::stoi(r.output.substr(t + 4));
  return p;
}

int Ping(const Mesh& m, uint32_t from, uint32_t to, int count) {
  return PingTtl(m, from, to, count).received;
}

TEST(NetnsMesh, DropsFollowProbabilitiesAndCutIsolates) {
  if (!CanCreateNamespaces()) GTEST_SKIP() << "needs root and ip netns (network namespaces)";
  if (RunCommand({"ping", "-V"}).exit_code != 0) GTEST_SKIP() << "no ping(8) on this machine";
  Mesh m = Mesh::Create(Tag(), {0, 1, 2}, /*with_sim=*/true, Subnet());
  ASSERT_EQ(m.nodes().size(), 4u);
  EXPECT_EQ(Ping(m, 1, 0, 20), 20);
  EXPECT_EQ(Ping(m, 2, 1, 20), 20);

  // 50% drop from 1 at 0 (the echo request) and nothing else: about half the pings come back.
  m.SetLinkDrops({{{1, 0}, 0.5}});
  const int got = Ping(m, 1, 0, 400);
  EXPECT_GT(got, 140);  // binomial(400, 0.5): mean 200, sd 10: 6 sd bounds
  EXPECT_LT(got, 260);
  const auto c = m.Count(1, 0);
  EXPECT_NEAR(static_cast<double>(c.dropped) / static_cast<double>(c.dropped + c.accepted), 0.5,
              0.1);

  // Cut node 2: nothing from it arrives anywhere, nothing reaches it; the rest still talk.
  m.Cut(2);
  EXPECT_EQ(Ping(m, 2, 0, 10), 0);
  EXPECT_EQ(Ping(m, 0, 2, 10), 0);
  EXPECT_EQ(Ping(m, 1, 0, 10), 10);
  EXPECT_EQ(m.Count(2, 0).accepted, 0u);
  EXPECT_EQ(m.Count(2, 1).accepted, 0u);
  EXPECT_GT(m.Count(2, 0).dropped, 0u);
  // The simulator's namespace is never subject to drops.
  EXPECT_EQ(Ping(m, kSimNode, 0, 10), 10);
}

TEST(NetnsMesh, ThreeHopChainRelaysHopByHopAndACutRelayStopsIt) {
  if (!CanCreateNamespaces()) GTEST_SKIP() << "needs root and ip netns (network namespaces)";
  if (RunCommand({"ping", "-V"}).exit_code != 0) GTEST_SKIP() << "no ping(8) on this machine";
  // Base 0 and a chain 3 - 2 - 1 - 0: every pair that is not adjacent is cut.
  Mesh m = Mesh::Create(Tag(), {0, 1, 2, 3}, /*with_sim=*/true, Subnet());
  auto chain = [](double adjacent_drop) {
    std::map<std::pair<uint32_t, uint32_t>, double> d;
    for (uint32_t a = 0; a < 4; ++a)
      for (uint32_t b = 0; b < 4; ++b)
        if (a != b) d[{a, b}] = (a > b ? a - b : b - a) >= 2 ? 1.0 : adjacent_drop;
    return d;
  };
  m.SetLinkDrops(chain(0.0));
  // Without routes every node sends directly: 3 does not reach 0.
  EXPECT_EQ(Ping(m, 3, 0, 5), 0);
  EXPECT_GT(m.Count(3, 0).dropped, 0u);

  // Routes along the chain, both ways.
  m.SetRoutes({{3, {{0, 2}, {1, 2}}}, {2, {{0, 1}}}, {1, {{3, 2}}}, {0, {{3, 1}, {2, 1}}}});
  m.SetLinkDrops(chain(0.0));  // fresh counters
  const PingResult through = PingTtl(m, 3, 0, 20);
  EXPECT_EQ(through.received, 20);
  // The reply left 0 with TTL 64 and was forwarded by 1 and 2: three hops.
  EXPECT_EQ(through.ttl, 62);
  const auto t0 = m.SetLinkDrops(chain(0.0));
  // Nothing went over the cut direct links: the routes carried everything.
  EXPECT_EQ(t0.links.at({3, 0}).accepted + t0.links.at({3, 0}).dropped, 0u);
  EXPECT_EQ(t0.links.at({3, 1}).accepted + t0.links.at({3, 1}).dropped, 0u);
  EXPECT_EQ(t0.links.at({3, 2}).accepted, 20u);
  EXPECT_EQ(t0.links.at({2, 1}).accepted, 20u);
  EXPECT_EQ(t0.links.at({1, 0}).accepted, 20u);
  EXPECT_EQ(t0.sent.at({3, 0}), 20u);
  EXPECT_EQ(t0.received.at({3, 0}), 20u);

  // 20% loss on every link: each hop drops on its own. Echo requests reach 0 with 0.8^3 and a
  // round trip succeeds with 0.8^6 = 0.26.
  m.SetLinkDrops(chain(0.2));
  const int got = Ping(m, 3, 0, 500);
  EXPECT_GT(got, 90);  // binomial(500, 0.262): mean 131, sd 9.8: 4 sd bounds
  EXPECT_LT(got, 172);
  const auto t = m.SetLinkDrops(chain(0.2));
  const auto hop = [&](uint32_t a, uint32_t b) {
    const auto& c = t.links.at({a, b});
    return static_cast<double>(c.accepted + c.dropped);
  };
  EXPECT_EQ(hop(3, 2), 500.0);  // every request met the first hop
  // Each later hop sees only what the one before let through.
  EXPECT_NEAR(hop(2, 1) / hop(3, 2), 0.8, 0.06);
  EXPECT_NEAR(hop(1, 0) / hop(2, 1), 0.8, 0.07);
  EXPECT_NEAR(static_cast<double>(t.received.at({3, 0})) / static_cast<double>(t.sent.at({3, 0})),
              0.512, 0.07);

  // The middle relay is cut: it forwards nothing, so nothing gets through.
  auto cut = chain(0.0);
  for (uint32_t o : {0u, 1u, 3u}) cut[{o, 2}] = cut[{2, o}] = 1.0;
  m.SetLinkDrops(cut);
  EXPECT_EQ(Ping(m, 3, 0, 10), 0);
  EXPECT_EQ(Ping(m, 0, 3, 10), 0);
  const auto tc = m.SetLinkDrops(cut);
  EXPECT_EQ(tc.links.at({2, 1}).accepted + tc.links.at({2, 1}).dropped, 0u);
  EXPECT_GT(tc.links.at({3, 2}).dropped, 0u);
  // Mesh::Cut does the same.
  m.SetLinkDrops(chain(0.0));
  EXPECT_EQ(Ping(m, 3, 0, 5), 5);
  m.Cut(2);
  EXPECT_EQ(Ping(m, 3, 0, 5), 0);
  EXPECT_EQ(Ping(m, 1, 0, 5), 5);
  // Routes are rewritten only when they change, and removed when they go back to direct.
  m.SetRoutes({});
  m.SetLinkDrops(chain(0.0));
  EXPECT_EQ(Ping(m, 3, 0, 5), 0);
  EXPECT_EQ(Ping(m, 1, 0, 5), 5);
}

}  // namespace
}  // namespace meshsense::netns
