// The emulated mesh: namespaces on a bridge pass traffic, drops follow the configured
// probabilities, a cut node neither sends nor receives anything. Real packets (ping) between the
// namespaces; skipped when this process may not create namespaces.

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

int Ping(const Mesh& m, uint32_t from, uint32_t to, int count) {
  auto argv = m.Exec(from);
  for (const char* a : {"ping", "-q", "-n", "-i", "0.002", "-W", "1", "-c"}) argv.push_back(a);
  argv.push_back(std::to_string(count));
  argv.push_back(m.node(to).ip);
  const auto r = RunCommand(argv);
  // "N packets transmitted, M received"
  const auto pos = r.output.find(" received");
  if (pos == std::string::npos) return 0;
  auto start = r.output.rfind(',', pos);
  return std::stoi(r.output.substr(start + 1, pos - start - 1));
}

TEST(NetnsMesh, DropsFollowProbabilitiesAndCutIsolates) {
  if (!CanCreateNamespaces()) GTEST_SKIP() << "needs root and ip netns (network namespaces)";
  if (RunCommand({"ping", "-V"}).exit_code != 0) GTEST_SKIP() << "no ping(8) on this machine";
  Mesh m = Mesh::Create(Tag(), {0, 1, 2}, /*with_sim=*/true, Subnet());
  ASSERT_EQ(m.nodes().size(), 4u);
  EXPECT_EQ(Ping(m, 1, 0, 20), 20);
  EXPECT_EQ(Ping(m, 2, 1, 20), 20);

  // 50% drop from 1 at 0 (the echo request) and nothing else: about half the pings come back.
  m.SetDrops({{{1, 0}, 0.5}});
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

}  // namespace
}  // namespace meshsense::netns
