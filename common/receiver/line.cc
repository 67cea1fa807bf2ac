#include "common/receiver/line.h"

#include <algorithm>
#include <cmath>

#include "common/models/rssi.h"

namespace meshsense::receiver {

namespace {

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsBlank(s.back())) s.remove_suffix(1);
  return s;
}

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// Unsigned decimal; kNonNumeric unless all digits, kOutOfRange above `max`.
LineError ParseUnsigned(std::string_view s, uint64_t max, uint64_t* out) {
  if (s.empty()) return LineError::kNonNumeric;
  uint64_t v = 0;
  for (char c : s) {
    if (!IsDigit(c)) return LineError::kNonNumeric;
    v = v * 10 + static_cast<uint64_t>(c - '0');
    if (v > max) {
      // Keep scanning so "12x" after an overflow is still reported as non-numeric.
      for (char d : s)
        if (!IsDigit(d)) return LineError::kNonNumeric;
      return LineError::kOutOfRange;
    }
  }
  *out = v;
  return LineError::kNone;
}

// Signed decimal with an optional fraction ("-67", "-67.5", "+3"); at most 12 characters.
LineError ParseDecimal(std::string_view s, double* out) {
  if (s.empty()) return LineError::kNonNumeric;
  size_t i = 0;
  bool neg = false;
  if (s[0] == '-' || s[0] == '+') {
    neg = s[0] == '-';
    i = 1;
  }
  double v = 0, scale = 1;
  bool digits = false, dot = false;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '.' && !dot) {
      dot = true;
      continue;
    }
    if (!IsDigit(c)) return LineError::kNonNumeric;
    digits = true;
    if (dot) {
      scale *= 0.1;
      v += (c - '0') * scale;
    } else {
      v = v * 10 + (c - '0');
    }
  }
  if (!digits) return LineError::kNonNumeric;
  if (s.size() > 12) return LineError::kOutOfRange;  // no receiver prints that many digits
  *out = neg ? -v : v;
  return LineError::kNone;
}

}  // namespace

const char* LineErrorName(LineError e) {
  switch (e) {
    case LineError::kNone:
      return "rx_ok";
    case LineError::kEmpty:
      return "rx_empty";
    case LineError::kGarbage:
      return "rx_garbage";
    case LineError::kFormat:
      return "rx_format";
    case LineError::kNonNumeric:
      return "rx_non_numeric";
    case LineError::kOutOfRange:
      return "rx_out_of_range";
    case LineError::kUnknownMac:
      return "rx_unknown_mac";
    case LineError::kOverlong:
      return "rx_overlong";
    case LineError::kPartial:
      return "rx_partial";
  }
  return "rx_unknown";
}

bool ParseMac(std::string_view text, uint64_t* mac) {
  if (text.size() != 17) return false;
  const char sep = text[2];
  if (sep != ':' && sep != '-') return false;
  uint64_t v = 0;
  for (int i = 0; i < 6; ++i) {
    const int hi = HexDigit(text[3 * i]), lo = HexDigit(text[3 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    if (i < 5 && text[3 * i + 2] != sep) return false;
    v = (v << 8) | static_cast<uint64_t>(hi * 16 + lo);
  }
  *mac = v;
  return true;
}

LineParser::LineParser(ParserOptions options) : options_(std::move(options)) {
  macs_ = options_.macs;
  std::sort(macs_.begin(), macs_.end());
}

LineError LineParser::Parse(std::string_view line, Reading* out) const {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  for (char c : line) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && c != '\t') || u > 0x7e) return LineError::kGarbage;
  }
  line = Trim(line);
  if (line.empty()) return LineError::kEmpty;
  const size_t comma = line.find(',');
  if (comma == std::string_view::npos || line.find(',', comma + 1) != std::string_view::npos)
    return LineError::kFormat;
  const std::string_view first = Trim(line.substr(0, comma));
  const std::string_view second = Trim(line.substr(comma + 1));
  if (first.empty() || second.empty()) return LineError::kFormat;

  // A MAC has a separator at its third character; an emitter id is all digits.
  const bool looks_mac = first.size() >= 3 && (first[2] == ':' || first[2] == '-');
  if (looks_mac) {
    if (options_.format == Format::k433) return LineError::kFormat;
    uint64_t mac = 0;
    if (!ParseMac(first, &mac)) return LineError::kNonNumeric;
    double dbm = 0;
    if (LineError e = ParseDecimal(second, &dbm); e != LineError::kNone) return e;
    if (!(dbm >= options_.wifi_min_dbm && dbm <= options_.wifi_max_dbm))
      return LineError::kOutOfRange;
    auto it = std::lower_bound(macs_.begin(), macs_.end(), std::make_pair(mac, uint32_t{0}));
    if (it == macs_.end() || it->first != mac) return LineError::kUnknownMac;
    out->emitter_id = it->second;
    out->rssi_dbm = static_cast<float>(dbm);
    out->kind = LineKind::kWifi;
    out->raw_byte = -1;
    return LineError::kNone;
  }
  if (options_.format == Format::kWifi) {
    // A WiFi receiver never sends a bare id; say why precisely when the id is not even numeric.
    for (char c : first)
      if (!IsDigit(c)) return LineError::kNonNumeric;
    return LineError::kFormat;
  }
  uint64_t id = 0, byte = 0;
  if (LineError e = ParseUnsigned(first, options_.max_emitter_id, &id); e != LineError::kNone)
    return e;
  if (LineError e = ParseUnsigned(second, 255, &byte); e != LineError::kNone) return e;
  out->emitter_id = static_cast<uint32_t>(id);
  out->raw_byte = static_cast<int>(byte);
  out->rssi_dbm = static_cast<float>(models::ReceiverByteToDbm(static_cast<int>(byte)));
  out->kind = LineKind::k433;
  return LineError::kNone;
}

}  // namespace meshsense::receiver
