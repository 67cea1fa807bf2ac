#include "common/io/serial.h"

#include <string>

#include <gtest/gtest.h>

namespace meshsense::io {
namespace {

std::string ReadSome(SerialPort& port, size_t want) {
  std::string got;
  char buf[256];
  for (int i = 0; i < 100 && got.size() < want; ++i) {
    const ssize_t n = port.Read(buf, sizeof(buf), 50);
    if (n < 0) break;
    got.append(buf, static_cast<size_t>(n));
  }
  return got;
}

TEST(Serial, SupportedBauds) {
  EXPECT_TRUE(IsSupportedBaud(57600));
  EXPECT_TRUE(IsSupportedBaud(115200));
  EXPECT_FALSE(IsSupportedBaud(12345));
}

TEST(Serial, RawModePassesCrLfAndBinaryUntouched) {
  PseudoTerminal pty;
  SerialPort port;
  std::string err;
  ASSERT_TRUE(port.Open(pty.slave_path(), 57600, &err)) << err;
  const std::string bytes = std::string("17,143\r\n\x03\x1a\x7f\xff", 12) + "x\n";
  ASSERT_TRUE(pty.Write(bytes));
  EXPECT_EQ(ReadSome(port, bytes.size()), bytes);
}

TEST(Serial, ReadTimesOutWithoutData) {
  PseudoTerminal pty;
  SerialPort port;
  ASSERT_TRUE(port.Open(pty.slave_path(), 9600, nullptr));
  char buf[8];
  EXPECT_EQ(port.Read(buf, sizeof(buf), 20), 0);
}

TEST(Serial, DeviceGoingAwayIsReported) {
  auto pty = std::make_unique<PseudoTerminal>();
  SerialPort port;
  ASSERT_TRUE(port.Open(pty->slave_path(), 115200, nullptr));
  pty->Close();
  char buf[8];
  ssize_t r = 0;
  for (int i = 0; i < 20 && r == 0; ++i) r = port.Read(buf, sizeof(buf), 50);
  EXPECT_EQ(r, -1);
  EXPECT_FALSE(port.is_open());
}

TEST(Serial, MissingDeviceAndNonTerminalFailWithReason) {
  SerialPort port;
  std::string err;
  EXPECT_FALSE(port.Open("/nonexistent/ttyRF0", 57600, &err));
  EXPECT_NE(err.find("/nonexistent/ttyRF0"), std::string::npos);
  EXPECT_FALSE(port.Open("/dev/null", 57600, &err));
  EXPECT_NE(err.find("terminal"), std::string::npos) << err;
}

}  // namespace
}  // namespace meshsense::io
