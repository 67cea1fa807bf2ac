// libFuzzer target: the RF receivers' serial line framer and parser (common/receiver/line.h).
// The input is a byte stream as it comes off the serial port, fed in chunks whose sizes come from
// the first byte; every line is parsed by the three parser configurations.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "common/receiver/line.h"

namespace {

using meshsense::receiver::Format;
using meshsense::receiver::LineError;
using meshsense::receiver::LineErrorName;
using meshsense::receiver::LineFramer;
using meshsense::receiver::LineKind;
using meshsense::receiver::LineParser;
using meshsense::receiver::ParserOptions;
using meshsense::receiver::Reading;

LineParser MakeParser(Format f) {
  ParserOptions o;
  o.format = f;
  o.max_emitter_id = 1000;
  o.macs = {{0x0a1b2c3d4e5fULL, 7}, {0x020000000007ULL, 9}, {0xffffffffffffULL, 1}};
  return LineParser(o);
}

void Check(bool ok) {
  if (!ok) std::abort();
}

void ParseAll(const LineParser& p, std::string_view line) {
  Reading r;
  const LineError e = p.Parse(line, &r);
  Check(LineErrorName(e) != nullptr);
  if (e != LineError::kNone) return;
  Check(std::isfinite(r.rssi_dbm));
  if (r.kind == LineKind::k433) {
    Check(r.raw_byte >= 0 && r.raw_byte <= 255 && r.emitter_id <= 1000);
  } else {
    Check(r.raw_byte == -1 && r.rssi_dbm >= -130.0f && r.rssi_dbm <= 20.0f);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const LineParser parsers[] = {MakeParser(Format::kAuto), MakeParser(Format::k433),
                                       MakeParser(Format::kWifi)};
  if (size == 0) return 0;
  const size_t chunk = 1 + data[0] % 64;
  ++data;
  --size;
  LineFramer framer(80);
  size_t overlong = 0;
  for (size_t off = 0; off < size; off += chunk) {
    const size_t n = size - off < chunk ? size - off : chunk;
    framer.Feed(
        reinterpret_cast<const char*>(data + off), n,
        [&](std::string_view line) {
          Check(line.size() <= 80);
          for (const auto& p : parsers) ParseAll(p, line);
        },
        [&](LineError e) {
          Check(e == LineError::kOverlong);
          ++overlong;
        });
    Check(framer.pending() <= 80);
  }
  framer.Reset();
  Check(framer.pending() == 0);
  // The whole input as one line too (the parser must not rely on the framer's limit).
  for (const auto& p : parsers)
    ParseAll(p, std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
