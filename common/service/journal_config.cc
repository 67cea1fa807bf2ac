#include "common/service/journal_config.h"

#include <cstdint>

namespace meshsense {

io::JournalOptions ReadJournalOptions(const Config& c, const JournalDefaults& d) {
  io::JournalOptions o;
  o.path = c.Get<std::string>("journal", "");
  if (o.path.empty()) o.path = io::DefaultDataDir() + "/" + d.file;
  o.sync_interval_s = c.GetInRange<double>("journal_sync_interval_s", d.sync_interval_s, 0.0, 60.0);
  o.segment_bytes = c.GetInRange<uint64_t>("journal_segment_bytes", uint64_t{64} << 20,
                                           uint64_t{64} << 10, uint64_t{1} << 36);
  o.retain_segments = c.GetInRange<int>("journal_retain_segments", d.retain_segments, 0, 100000);
  if (o.retain_segments == 1)
    c.Fail("journal_retain_segments",
           "must be 0 (keep all) or at least 2 (the segment being written and one complete one)");
  return o;
}

}  // namespace meshsense
