// libFuzzer target: the YAML config loader (common/util/config.h). The input is a config file; it
// is read the way services read theirs (typed Get/Require/GetInRange/GetList/GetChoice, Section,
// Sections, Skip, Finish). Every problem must surface as a ConfigError, never as another
// exception, a crash or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/util/config.h"

using meshsense::Config;
using meshsense::ConfigError;

namespace {

template <class F>
void Try(F&& f) {
  try {
    f();
  } catch (const ConfigError&) {
  }
}

void ReadView(const Config& c) {
  for (const char* key : {"a", "b", "name", "dds.domain_id", "dds.peers", "x.y.z"}) {
    Try([&] { (void)c.Has(key); });
    Try([&] { (void)c.Get<int>(key, 1); });
    Try([&] { (void)c.Get<int64_t>(key, 1); });
    Try([&] { (void)c.Get<uint32_t>(key, 1); });
    Try([&] { (void)c.Get<uint64_t>(key, 1); });
    Try([&] { (void)c.Get<uint8_t>(key, 1); });
    Try([&] { (void)c.Get<double>(key, 1.0); });
    Try([&] { (void)c.Get<float>(key, 1.0f); });
    Try([&] { (void)c.Get<bool>(key, false); });
    Try([&] { (void)c.Get<std::string>(key, ""); });
    Try([&] { (void)c.Require<double>(key); });
    Try([&] { (void)c.GetInRange<double>(key, 0.5, 0.0, 1.0); });
    Try([&] { (void)c.GetInRange<int>(key, 5, -10, 10); });
    Try([&] { (void)c.GetList<double>(key, {}); });
    Try([&] { (void)c.GetList<std::string>(key, {}); });
    Try([&] { (void)c.GetList<uint32_t>(key, {}); });
    Try([&] { (void)c.GetChoice(key, "x", {"x", "y"}); });
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  try {
    const Config c = Config::FromString(yaml, "fuzz.yaml");
    ReadView(c);
    Try([&] {
      const Config s = c.Section("dds");
      ReadView(s);
      ReadView(s.Section("x"));
    });
    Try([&] {
      for (const Config& item : c.Sections("items")) ReadView(item);
    });
    Try([&] { c.Skip("mission"); });
    Try([&] { c.Finish(); });
    Try([&] { c.Fail("a", "is wrong"); });
  } catch (const ConfigError&) {
  }
  return 0;
}
