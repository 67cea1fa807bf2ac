// The sd_notify receiver: messages arrive, and the temporary directory it made for its socket is
// gone with it.
#include "common/process/notify_listener.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>

namespace meshsense {
namespace {

void Send(const std::string& path, const std::string& text) {
  const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  EXPECT_EQ(
      sendto(fd, text.data(), text.size(), 0, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)),
      static_cast<ssize_t>(text.size()));
  close(fd);
}

TEST(NotifyListener, ItsOwnTemporaryDirectoryLeavesWithIt) {
  std::filesystem::path dir;
  {
    NotifyListener l;
    dir = std::filesystem::path(l.path()).parent_path();
    ASSERT_TRUE(std::filesystem::is_directory(dir));
    EXPECT_EQ(dir.filename().string().rfind("meshsense-notify-", 0), 0u) << dir;
    Send(l.path(), "READY=1\nSTATUS=up");
    EXPECT_TRUE(l.WaitFor("READY=1", 5.0));
  }
  EXPECT_FALSE(std::filesystem::exists(dir)) << dir << " left behind";
}

TEST(NotifyListener, AGivenPathKeepsItsDirectory) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("notify_listener_test." + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "n.sock").string();
  {
    NotifyListener l(path);
    EXPECT_TRUE(std::filesystem::exists(path));
  }
  EXPECT_FALSE(std::filesystem::exists(path)) << "the socket is removed";
  EXPECT_TRUE(std::filesystem::is_directory(dir)) << "the caller's directory is not";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace meshsense
