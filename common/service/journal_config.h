#pragma once
/// The journal keys of a service's config section, read the same way by every service that
/// journals (ingest, fusion; docs/datapath.md, "Journal format"): `journal` (path), `journal_sync_
/// interval_s`, `journal_segment_bytes`, `journal_retain_segments`.

#include <string>

#include "common/io/journal.h"
#include "common/util/config.h"

namespace meshsense {

struct JournalDefaults {
  std::string file;        ///< in io::DefaultDataDir() when `journal` is not given
  double sync_interval_s;  ///< 0: fdatasync in every Flush()
  int retain_segments;     ///< 0: keep every segment
};

/// Fails (ConfigError naming the key) on a value out of range; `journal_retain_segments: 1` is
/// refused (a complete, synced segment must be kept beside the one being written).
io::JournalOptions ReadJournalOptions(const Config& c, const JournalDefaults& d);

}  // namespace meshsense
