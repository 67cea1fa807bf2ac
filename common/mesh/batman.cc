#include "common/mesh/batman.h"

#include <sstream>

namespace meshsense::mesh {

namespace {
bool IsMac(const std::string& s) {
  if (s.size() != 17) return false;
  for (size_t i = 0; i < 17; ++i) {
    if (i % 3 == 2) {
      if (s[i] != ':') return false;
    } else if (!std::isxdigit(static_cast<unsigned char>(s[i]))) {
      return false;
    }
  }
  return true;
}
}  // namespace

std::map<std::string, BatmanOriginator> ParseBatmanOriginators(const std::string& text,
                                                               int* bad_lines) {
  std::map<std::string, BatmanOriginator> out;
  std::map<std::string, bool> best;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ls(line);
    std::string tok;
    bool star = false;
    ls >> tok;
    if (tok == "*") {
      star = true;
      ls >> tok;
    }
    BatmanOriginator o;
    std::string seen, tq, hop;
    ls >> seen >> tq >> hop;
    bool ok = IsMac(tok) && IsMac(hop) && seen.size() > 1 && seen.back() == 's' && tq.size() > 2 &&
              tq.front() == '(' && tq.back() == ')';
    if (ok) {
      try {
        o.last_seen_s = std::stod(seen.substr(0, seen.size() - 1));
        o.tq = std::stoi(tq.substr(1, tq.size() - 2));
        ok = o.tq >= 0 && o.tq <= 255;
      } catch (...) {
        ok = false;
      }
    }
    if (!ok) {
      if (bad_lines) ++*bad_lines;
      continue;
    }
    o.mac = tok;
    o.next_hop = hop;
    auto it = out.find(o.mac);
    if (it == out.end() || (star && !best[o.mac]) || (!best[o.mac] && o.tq > it->second.tq)) {
      out[o.mac] = o;
      best[o.mac] = best[o.mac] || star;
    }
  }
  return out;
}

}  // namespace meshsense::mesh
