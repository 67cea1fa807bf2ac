// TcpForward: bytes go both ways between a client in this namespace and a server in this one or in
// another network namespace (the console's path in a simulated mission); nothing is left open.

#include "common/netns/forward.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <future>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "common/netns/command.h"

namespace meshsense::netns {
namespace {

sockaddr_in Loopback(int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}

/// An upper-casing echo server on 127.0.0.1 (port chosen by the kernel) of the namespace at
/// `ns_path` ("" = this one), answering one connection.
class Server {
 public:
  explicit Server(const std::string& ns_path) {
    std::promise<int> port;
    auto ready = port.get_future();
    thread_ = std::thread([this, ns_path, &port] {
      if (!ns_path.empty()) {
        const int fd = open(ns_path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0 || setns(fd, CLONE_NEWNET) != 0) {
          port.set_value(-1);
          return;
        }
        close(fd);
      }
      listen_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
      timeval tv{5, 0};  // accept and recv give up after 5 s: the test never hangs
      setsockopt(listen_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
      sockaddr_in a = Loopback(0);
      socklen_t len = sizeof(a);
      bind(listen_, reinterpret_cast<sockaddr*>(&a), sizeof(a));
      listen(listen_, 4);
      getsockname(listen_, reinterpret_cast<sockaddr*>(&a), &len);
      port.set_value(ntohs(a.sin_port));
      const int c = accept(listen_, nullptr, nullptr);
      if (c >= 0) setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
      char buf[256];
      ssize_t n;
      while (c >= 0 && (n = recv(c, buf, sizeof(buf), 0)) > 0) {
        for (ssize_t i = 0; i < n; ++i) buf[i] = static_cast<char>(toupper(buf[i]));
        send(c, buf, static_cast<size_t>(n), MSG_NOSIGNAL);
      }
      if (c >= 0) close(c);
    });
    port_ = ready.get();
  }
  ~Server() {
    thread_.join();
    if (listen_ >= 0) close(listen_);
  }
  int port() const { return port_; }

 private:
  std::thread thread_;
  int listen_ = -1;
  int port_ = -1;
};

std::string RoundTrip(int port, const std::string& text) {
  const int s = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  timeval tv{5, 0};
  setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  const sockaddr_in a = Loopback(port);
  std::string got;
  if (connect(s, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) == 0 &&
      send(s, text.data(), text.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(text.size())) {
    char buf[256];
    ssize_t n;
    while (got.size() < text.size() && (n = recv(s, buf, sizeof(buf), 0)) > 0) got.append(buf, n);
  }
  close(s);
  return got;
}

TEST(TcpForward, CopiesBothWaysWithinThisNamespace) {
  Server server("");
  ASSERT_GT(server.port(), 0);
  TcpForward f("127.0.0.1", 0);
  ASSERT_GT(f.port(), 0);
  f.Start("", "127.0.0.1", server.port());
  EXPECT_EQ(RoundTrip(f.port(), "hello console"), "HELLO CONSOLE");
  EXPECT_EQ(f.connections(), 1u);
}

TEST(TcpForward, ReachesLoopbackOfAnotherNamespace) {
  if (geteuid() != 0 || RunCommand({"ip", "netns", "list"}).exit_code != 0)
    GTEST_SKIP() << "needs root and ip netns (network namespaces)";
  const std::string ns = "msfwd" + std::to_string(getpid());
  RunChecked({"ip", "netns", "add", ns});
  RunChecked({"ip", "-n", ns, "link", "set", "lo", "up"});
  {
    Server server("/run/netns/" + ns);
    ASSERT_GT(server.port(), 0);
    TcpForward f("127.0.0.1", 0);
    f.Start("/run/netns/" + ns, "127.0.0.1", server.port());
    // The server's port exists only in the other namespace: the forwarder is the way in.
    EXPECT_EQ(RoundTrip(f.port(), "ground"), "GROUND");
  }
  RunCommand({"ip", "netns", "delete", ns});
}

TEST(TcpForward, RefusesAnAddressInUse) {
  TcpForward a("127.0.0.1", 0);
  EXPECT_THROW(TcpForward("127.0.0.1", a.port()), std::runtime_error);
  EXPECT_THROW(TcpForward("not-an-address", 0), std::runtime_error);
}

}  // namespace
}  // namespace meshsense::netns
