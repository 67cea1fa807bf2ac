#pragma once
/// B.A.T.M.A.N.-adv originator table (`batctl o -H`): the transmit quality TQ (0..255) of the best
/// route to each originator.

#include <map>
#include <string>

namespace meshsense::mesh {

struct BatmanOriginator {
  std::string mac;
  std::string next_hop;
  double last_seen_s = 0;
  int tq = 0;  ///< 0..255
};

/// Parses `batctl o -H` output; keeps the best ('*') entry per originator (else the highest TQ).
/// Lines that do not parse are skipped; `bad_lines` counts them if given.
std::map<std::string, BatmanOriginator> ParseBatmanOriginators(const std::string& text,
                                                               int* bad_lines = nullptr);

}  // namespace meshsense::mesh
