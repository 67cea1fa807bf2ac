#pragma once
/// The RF receivers' serial line formats (docs/receiver.md), parsed without allocation:
///   433 MHz RFM22B receiver:  `<emitter_id>,<rssi_byte>`   e.g. `17,143`  (dBm by eq. 4.1)
///   WiFi receiver:            `<mac>,<rssi_dbm>`           e.g. `0a:1b:2c:3d:4e:5f,-67`
/// Lines end in LF or CRLF. Spaces and tabs around a field are tolerated; anything else that does
/// not match is an error of one kind (LineError), counted and dropped by the caller.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

namespace meshsense::receiver {

/// Why a line was dropped. Each kind has a stable counter name (LineErrorName).
enum class LineError : uint8_t {
  kNone = 0,
  kEmpty,       ///< nothing but blanks
  kGarbage,     ///< a byte outside printable ASCII (noise on the line, wrong baud rate)
  kFormat,      ///< wrong number of fields, or a form this receiver is not configured for
  kNonNumeric,  ///< a field that should be a number is not
  kOutOfRange,  ///< a number outside its range (byte > 255, id too large, dBm implausible)
  kUnknownMac,  ///< a WiFi MAC that has no emitter id in the config
  kOverlong,    ///< longer than the line limit (found by LineFramer)
  kPartial,     ///< a line cut off by the device going away (found by LineFramer::Reset)
};
inline constexpr size_t kLineErrorKinds = 9;

/// Counter name of a kind ("rx_garbage", ...); <= 31 characters.
const char* LineErrorName(LineError e);

enum class LineKind : uint8_t { k433, kWifi };

/// One parsed measurement line.
struct Reading {
  uint32_t emitter_id = 0;
  float rssi_dbm = 0;  ///< [dBm]; for 433 MHz lines eq. 4.1 of raw_byte
  LineKind kind = LineKind::k433;
  int raw_byte = -1;  ///< the receiver byte (433 MHz lines), else -1
};

enum class Format : uint8_t { kAuto, k433, kWifi };

struct ParserOptions {
  Format format = Format::kAuto;
  uint32_t max_emitter_id = 65535;  ///< largest 433 MHz emitter id accepted
  float wifi_min_dbm = -130.0f;     ///< WiFi dBm outside [min, max] is out of range
  float wifi_max_dbm = 20.0f;
  /// WiFi MAC (48 bits, as parsed by ParseMac) -> emitter id.
  std::vector<std::pair<uint64_t, uint32_t>> macs;
};

/// Parses `aa:bb:cc:dd:ee:ff` (or with '-'; either case) into 48 bits; false if it is not one.
bool ParseMac(std::string_view text, uint64_t* mac);

class LineParser {
 public:
  explicit LineParser(ParserOptions options = {});
  /// Parses one line without its terminator (a trailing CR is tolerated).
  LineError Parse(std::string_view line, Reading* out) const;

 private:
  ParserOptions options_;
  std::vector<std::pair<uint64_t, uint32_t>> macs_;  // sorted by MAC
};

/// Splits a byte stream into lines. LF ends a line and a CR right before it is dropped; a line
/// longer than `max_line_bytes` is reported once as kOverlong and skipped up to the next LF.
/// Uses one fixed buffer: no allocation per line.
class LineFramer {
 public:
  explicit LineFramer(size_t max_line_bytes = 80) : buf_(max_line_bytes) {}

  /// Feeds bytes; calls on_line(std::string_view) for every complete line (without CR/LF) and
  /// on_error(LineError::kOverlong) for every overlong one.
  template <class OnLine, class OnError>
  void Feed(const char* data, size_t n, OnLine&& on_line, OnError&& on_error) {
    for (size_t i = 0; i < n; ++i) {
      const char c = data[i];
      if (c == '\n') {
        if (overflow_) {
          overflow_ = false;
        } else {
          size_t len = len_;
          if (len > 0 && buf_[len - 1] == '\r') --len;
          on_line(std::string_view(buf_.data(), len));
        }
        len_ = 0;
        continue;
      }
      if (overflow_) continue;
      if (len_ == buf_.size()) {
        overflow_ = true;
        len_ = 0;
        on_error(LineError::kOverlong);
        continue;
      }
      buf_[len_++] = c;
    }
  }
  /// Discards a partial line (the device went away mid-line); true if there was one.
  bool Reset() {
    const bool partial = len_ > 0 && !overflow_;
    len_ = 0;
    overflow_ = false;
    return partial;
  }
  size_t pending() const { return len_; }

 private:
  std::vector<char> buf_;
  size_t len_ = 0;
  bool overflow_ = false;
};

}  // namespace meshsense::receiver
