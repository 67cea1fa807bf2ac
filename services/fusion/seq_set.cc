#include "services/fusion/seq_set.h"

#include <iterator>

namespace meshsense::fusion {

bool SeqSet::Insert(uint64_t seq) {
  if (seq == 0) return false;
  // Fast path: the next seq in order extends the last interval.
  if (!ranges_.empty()) {
    auto last = std::prev(ranges_.end());
    if (seq == last->second + 1) {
      last->second = seq;
      ++count_;
      return true;
    }
    if (seq >= last->first && seq <= last->second) return false;
  }
  auto next = ranges_.upper_bound(seq);  // first interval starting after seq
  if (next != ranges_.begin()) {
    auto prev = std::prev(next);
    if (seq <= prev->second) return false;
    if (prev->second + 1 == seq) {
      prev->second = seq;
      if (next != ranges_.end() && next->first == seq + 1) {
        prev->second = next->second;
        ranges_.erase(next);
      }
      ++count_;
      return true;
    }
  }
  if (next != ranges_.end() && next->first == seq + 1) {
    const uint64_t last = next->second;
    ranges_.erase(next);
    ranges_.emplace(seq, last);
  } else {
    ranges_.emplace(seq, seq);
  }
  ++count_;
  return true;
}

bool SeqSet::Contains(uint64_t seq) const {
  auto next = ranges_.upper_bound(seq);
  if (next == ranges_.begin()) return false;
  return seq <= std::prev(next)->second;
}

std::vector<std::pair<uint64_t, uint64_t>> SeqSet::Missing(size_t max) const {
  std::vector<std::pair<uint64_t, uint64_t>> out;
  uint64_t expect = 1;
  for (const auto& [first, last] : ranges_) {
    if (out.size() >= max) break;
    if (first > expect) out.emplace_back(expect, first - 1);
    expect = last + 1;
  }
  return out;
}

}  // namespace meshsense::fusion
