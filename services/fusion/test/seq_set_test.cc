#include "services/fusion/seq_set.h"

#include <algorithm>
#include <random>
#include <set>

#include <gtest/gtest.h>

namespace meshsense::fusion {
namespace {

TEST(SeqSet, InOrderIsOneInterval) {
  SeqSet s;
  for (uint64_t i = 1; i <= 1000; ++i) ASSERT_TRUE(s.Insert(i));
  EXPECT_EQ(s.intervals().size(), 1u);
  EXPECT_EQ(s.count(), 1000u);
  EXPECT_EQ(s.missing_count(), 0u);
  EXPECT_FALSE(s.Insert(500));
  EXPECT_FALSE(s.Insert(0));
}

TEST(SeqSet, GapsAreMissingRangesOldestFirst) {
  SeqSet s;
  for (uint64_t i : {1, 2, 3, 7, 8, 20}) s.Insert(i);
  EXPECT_EQ(s.missing_count(), 20u - 6u);
  using R = std::vector<std::pair<uint64_t, uint64_t>>;
  EXPECT_EQ(s.Missing(32), (R{{4, 6}, {9, 19}}));
  EXPECT_EQ(s.Missing(1), (R{{4, 6}}));
  // Filling merges intervals.
  for (uint64_t i = 4; i <= 6; ++i) s.Insert(i);
  EXPECT_EQ(s.Missing(32), (R{{9, 19}}));
  EXPECT_EQ(s.intervals().size(), 2u);
  SeqSet late_start;
  late_start.Insert(5);
  EXPECT_EQ(late_start.Missing(32), (R{{1, 4}}));
}

TEST(SeqSet, MatchesAReferenceSetUnderRandomOrder) {
  std::mt19937_64 rng(42);
  std::vector<uint64_t> seqs;
  for (uint64_t i = 1; i <= 2000; ++i) seqs.push_back(i);
  for (int i = 0; i < 500; ++i) seqs.push_back(1 + rng() % 2500);  // duplicates and beyond
  std::shuffle(seqs.begin(), seqs.end(), rng);
  SeqSet s;
  std::set<uint64_t> ref;
  for (uint64_t q : seqs) {
    EXPECT_EQ(s.Insert(q), ref.insert(q).second) << q;
  }
  EXPECT_EQ(s.count(), ref.size());
  EXPECT_EQ(s.highest(), *ref.rbegin());
  for (uint64_t q = 0; q <= 2600; ++q) EXPECT_EQ(s.Contains(q), ref.count(q) > 0) << q;
  uint64_t missing = 0;
  for (auto [a, b] : s.Missing(1000000)) {
    for (uint64_t q = a; q <= b; ++q) EXPECT_FALSE(ref.count(q));
    missing += b - a + 1;
  }
  EXPECT_EQ(missing, s.missing_count());
  // Intervals are disjoint and not adjacent.
  uint64_t prev_last = 0;
  bool first = true;
  for (auto [a, b] : s.intervals()) {
    if (!first) {
      EXPECT_GT(a, prev_last + 1);
    }
    first = false;
    EXPECT_GE(b, a);
    prev_last = b;
  }
}

}  // namespace
}  // namespace meshsense::fusion
