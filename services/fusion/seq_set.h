#pragma once
/// The set of sequence numbers held for one vehicle, as disjoint inclusive intervals, so that a
/// million measurements in order cost one interval and a gap is a range to ask for.

#include <cstddef>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace meshsense::fusion {

class SeqSet {
 public:
  /// Adds seq (>= 1); false when it was already held.
  bool Insert(uint64_t seq);
  bool Contains(uint64_t seq) const;
  /// Number of seqs held.
  uint64_t count() const { return count_; }
  /// Highest seq held (0 when empty).
  uint64_t highest() const { return ranges_.empty() ? 0 : ranges_.rbegin()->second; }
  /// Seqs in [1, highest()] not held.
  uint64_t missing_count() const { return highest() - count_; }
  /// The missing inclusive ranges in [1, highest()], oldest first, at most `max` of them.
  std::vector<std::pair<uint64_t, uint64_t>> Missing(size_t max) const;
  /// The held intervals (first -> last).
  const std::map<uint64_t, uint64_t>& intervals() const { return ranges_; }

 private:
  std::map<uint64_t, uint64_t> ranges_;  // first -> last, disjoint, not adjacent
  uint64_t count_ = 0;
};

}  // namespace meshsense::fusion
