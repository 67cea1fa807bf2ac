#include "common/util/config.h"

#include "common/util/search_areas.h"

#include <gtest/gtest.h>

namespace meshsense {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ReadsTypedValuesAndNestedKeys) {
  auto c = Config::FromString(
      "a: 3\nb: 2.5\nname: x\nflag: true\ndds:\n  domain_id: 7\n  peers: [a, b]\n", "good.yaml");
  EXPECT_EQ(c.Get<int>("a", 0), 3);
  EXPECT_DOUBLE_EQ(c.Get<double>("b", 0), 2.5);
  EXPECT_EQ(c.Get<std::string>("name", ""), "x");
  EXPECT_TRUE(c.Get<bool>("flag", false));
  EXPECT_EQ(c.Get<int>("dds.domain_id", 0), 7);
  EXPECT_EQ(c.GetList<std::string>("dds.peers", {}), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(c.Get<int>("absent", 42), 42);
  EXPECT_NO_THROW(c.Finish());
}

TEST(Config, SectionsShareTheRecordOfReadKeys) {
  auto c = Config::FromString("planner:\n  budget: 5000\nemitters:\n  - {id: 1, x: 2}\n", "s.yaml");
  EXPECT_EQ(c.Section("planner").Get<int>("budget", 0), 5000);
  auto list = c.Sections("emitters");
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].Require<int>("id"), 1);
  // emitters[0].x was never read.
  EXPECT_NE(ErrorOf([&] { c.Finish(); }).find("emitters[0].x"), std::string::npos);
  list[0].Get<double>("x", 0);
  EXPECT_NO_THROW(c.Finish());
}

TEST(Config, MissingKeyNamesFileAndKey) {
  auto c = Config::FromString("a: 1\n", "m.yaml");
  std::string e = ErrorOf([&] { c.Require<int>("gateway.port"); });
  EXPECT_EQ(e, "config error: m.yaml: key 'gateway.port' is required but missing");
}

TEST(Config, WrongTypeNamesTheValue) {
  auto c = Config::FromString("rate: fast\ncount: 1.5\nneg: -3\nlist: 4\n", "t.yaml");
  EXPECT_EQ(ErrorOf([&] { c.Get<double>("rate", 1.0); }),
            "config error: t.yaml: key 'rate' expected a number, got 'fast'");
  EXPECT_EQ(ErrorOf([&] { c.Get<int>("count", 1); }),
            "config error: t.yaml: key 'count' expected an integer, got '1.5'");
  EXPECT_EQ(ErrorOf([&] { c.Get<unsigned>("neg", 1u); }),
            "config error: t.yaml: key 'neg' expected a non-negative integer, got '-3'");
  EXPECT_NE(ErrorOf([&] { c.GetList<int>("list", {}); }).find("expected a list"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { c.Section("rate"); }).find("expected a mapping"), std::string::npos);
}

TEST(Config, RangeAndChoice) {
  auto c = Config::FromString("speed: 300\nmode: bogus\n", "r.yaml");
  EXPECT_EQ(ErrorOf([&] { c.GetInRange<double>("speed", 1, 0.1, 100); }),
            "config error: r.yaml: key 'speed' must be in [0.1, 100], got 300");
  EXPECT_EQ(ErrorOf([&] {
              c.GetChoice("mode", "netns", {"netns", "ideal"});
            }),
            "config error: r.yaml: key 'mode' must be one of {netns, ideal}, got 'bogus'");
}

TEST(Config, UnknownKeyIsRejected) {
  auto c = Config::FromString("node_id: 1\nplaner:\n  budget: 3\n", "u.yaml");
  c.Get<int>("node_id", 0);
  c.Section("planner").Get<int>("budget", 0);
  EXPECT_EQ(ErrorOf([&] { c.Finish(); }),
            "config error: u.yaml: key 'planer' is not a known setting (misspelt?)");
}

TEST(Config, InvalidYamlNamesTheLine) {
  std::string e = ErrorOf([] { Config::FromString("a: 1\nnot: [valid yaml\n", "bad.yaml"); });
  EXPECT_NE(e.find("bad.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("invalid YAML"), std::string::npos) << e;
  EXPECT_NE(ErrorOf([] { Config::FromString("- a\n- b\n", "list.yaml"); }).find("top level"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { Config::Load("/nonexistent/meshsense.yaml"); }).find("cannot open"),
            std::string::npos);
}

TEST(Config, NonFiniteNumbersAreRejected) {
  auto c = Config::FromString("x: .nan\ny: .inf\n", "n.yaml");
  EXPECT_NE(ErrorOf([&] { c.Get<double>("x", 0); }).find("finite"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { c.Get<double>("y", 0); }).find("finite"), std::string::npos);
}

TEST(SearchAreas, OneReaderOfTheSearchListForEveryService) {
  auto c = Config::FromString(
      "search:\n  - {emitter_id: 1, x_m: 850, y_m: 500, sigma_m: 250}\n"
      "  - {emitter_id: 2, x_m: -200, y_m: 950, kappa: 10.6, alpha: 3.4}\n",
      "s.yaml");
  const auto a = ReadSearchAreas(c);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].emitter_id, 1u);
  EXPECT_DOUBLE_EQ(a[0].x_m, 850);
  EXPECT_DOUBLE_EQ(a[0].sigma_m, 250);
  EXPECT_DOUBLE_EQ(a[0].kappa, 11.5);  // defaults
  EXPECT_DOUBLE_EQ(a[1].sigma_m, 300);
  EXPECT_DOUBLE_EQ(a[1].alpha, 3.4);
  EXPECT_NO_THROW(c.Finish()) << "every key read";
  EXPECT_TRUE(ReadSearchAreas(Config::FromString("a: 1\n", "n.yaml")).empty());
  EXPECT_NE(ErrorOf([] {
              ReadSearchAreas(Config::FromString(
                  "search:\n  - {emitter_id: 1, x_m: 0, y_m: 0}\n  - {emitter_id: 1, x_m: 5, "
                  "y_m: 5}\n",
                  "d.yaml"));
            }).find("listed twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ReadSearchAreas(Config::FromString(
                  "search:\n  - {emitter_id: 1, x_m: 0, y_m: 0, sigma_m: 0}\n", "r.yaml"));
            }).find("sigma_m"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ReadSearchAreas(Config::FromString("search:\n  - {x_m: 0, y_m: 0}\n", "m.yaml"));
            }).find("emitter_id"),
            std::string::npos);
}

}  // namespace
}  // namespace meshsense
