#include "common/receiver/line.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace meshsense::receiver {
namespace {

constexpr uint64_t kTestMac = 0x0a1b2c3d4e5full;

LineParser TestParser() {
  ParserOptions o;
  o.macs = {{kTestMac, 77}};
  return LineParser(o);
}

TEST(LineParser, Parses433LineWithEquation41) {
  Reading r;
  ASSERT_EQ(TestParser().Parse("17,143", &r), LineError::kNone);
  EXPECT_EQ(r.emitter_id, 17u);
  EXPECT_EQ(r.raw_byte, 143);
  EXPECT_EQ(r.kind, LineKind::k433);
  EXPECT_FLOAT_EQ(r.rssi_dbm, static_cast<float>(0.51 * 143 - 123.1));
}

TEST(LineParser, ParsesWifiLineAndMapsMac) {
  Reading r;
  ASSERT_EQ(TestParser().Parse("0A-1B-2C-3D-4E-5F, -67.5\r", &r), LineError::kNone);
  EXPECT_EQ(r.emitter_id, 77u);
  EXPECT_EQ(r.kind, LineKind::kWifi);
  EXPECT_FLOAT_EQ(r.rssi_dbm, -67.5f);
  EXPECT_EQ(r.raw_byte, -1);
}

TEST(LineParser, BoundsAreInclusive) {
  Reading r;
  auto p = TestParser();
  EXPECT_EQ(p.Parse("65535,255", &r), LineError::kNone);
  EXPECT_EQ(p.Parse("0,0", &r), LineError::kNone);
  EXPECT_EQ(p.Parse("65536,0", &r), LineError::kOutOfRange);
  EXPECT_EQ(p.Parse("0a:1b:2c:3d:4e:5f,-130", &r), LineError::kNone);
  EXPECT_EQ(p.Parse("0a:1b:2c:3d:4e:5f,20", &r), LineError::kNone);
}

TEST(LineParser, FormatRestrictionRejectsTheOtherForm) {
  Reading r;
  ParserOptions only433;
  only433.format = Format::k433;
  only433.macs = {{kTestMac, 77}};
  EXPECT_EQ(LineParser(only433).Parse("0a:1b:2c:3d:4e:5f,-67", &r), LineError::kFormat);
  ParserOptions wifi;
  wifi.format = Format::kWifi;
  EXPECT_EQ(LineParser(wifi).Parse("17,143", &r), LineError::kFormat);
}

TEST(LineParser, ParseMac) {
  uint64_t mac = 0;
  EXPECT_TRUE(ParseMac("ff:ee:dd:cc:bb:aa", &mac));
  EXPECT_EQ(mac, 0xffeeddccbbaaull);
  EXPECT_FALSE(ParseMac("ff:ee:dd:cc:bb-aa", &mac));
  EXPECT_FALSE(ParseMac("ff:ee:dd:cc:bb:a", &mac));
  EXPECT_FALSE(ParseMac("gg:ee:dd:cc:bb:aa", &mac));
}

TEST(LineFramer, SplitsLfAndCrlfAcrossChunks) {
  LineFramer f(16);
  std::vector<std::string> lines;
  int errors = 0;
  auto on_line = [&](std::string_view l) { lines.emplace_back(l); };
  auto on_err = [&](LineError) { ++errors; };
  const std::string stream = "1,2\r\n3,4\n5,";
  f.Feed(stream.data(), 7, on_line, on_err);
  f.Feed(stream.data() + 7, stream.size() - 7, on_line, on_err);
  EXPECT_EQ(lines, (std::vector<std::string>{"1,2", "3,4"}));
  EXPECT_EQ(f.pending(), 2u);
  f.Feed("6\n", 2, on_line, on_err);
  EXPECT_EQ(lines.back(), "5,6");
  EXPECT_EQ(errors, 0);
}

TEST(LineFramer, OverlongLineReportedOnceAndSkipped) {
  LineFramer f(8);
  std::vector<std::string> lines;
  std::vector<LineError> errors;
  const std::string stream = "123456789abcdefghij\n1,2\n12345678\n";
  f.Feed(
      stream.data(), stream.size(), [&](std::string_view l) { lines.emplace_back(l); },
      [&](LineError e) { errors.push_back(e); });
  EXPECT_EQ(lines, (std::vector<std::string>{"1,2", "12345678"}));
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], LineError::kOverlong);
}

TEST(LineFramer, ResetReportsPartialLine) {
  LineFramer f;
  f.Feed(
      "17,1", 4, [](std::string_view) {}, [](LineError) {});
  EXPECT_TRUE(f.Reset());
  EXPECT_FALSE(f.Reset());
}

std::string CorpusDir() {
  const char* d = std::getenv("MESHSENSE_SOURCE_DIR");
  return std::string(d ? d : MESHSENSE_SOURCE_DIR) + "/tests/corpus/receiver";
}

// Every line of every corpus file is classified as its file name says.
TEST(LineCorpus, EveryFileIsClassifiedAsNamed) {
  auto parser = TestParser();
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(CorpusDir())) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".txt") continue;
    ++files;
    const std::string expect = name.substr(0, name.size() - 4);
    std::ifstream in(entry.path(), std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string bytes = ss.str();
    LineFramer framer;
    int lines = 0;
    framer.Feed(
        bytes.data(), bytes.size(),
        [&](std::string_view l) {
          ++lines;
          Reading r;
          const LineError e = parser.Parse(l, &r);
          const std::string got = e == LineError::kNone ? "valid" : LineErrorName(e);
          EXPECT_EQ(got, expect) << name << ": '" << std::string(l) << "'";
        },
        [&](LineError e) {
          ++lines;
          EXPECT_EQ(std::string(LineErrorName(e)), expect) << name;
        });
    EXPECT_GT(lines, 0) << name;
    EXPECT_EQ(framer.pending(), 0u) << name << " ends without a newline";
  }
  EXPECT_GE(files, 8);
}

}  // namespace
}  // namespace meshsense::receiver
