#include "pipeline.h"

#include <iostream>

namespace meshsense::ping {

void AddPipelineFlags(CLI::App& app, PipelineOptions& o) {
  app.add_option("--rate", o.rate_hz, "with --pipeline: lines per second (0: as fast as possible)");
}

int RunPipeline(uint64_t, const PipelineOptions&, bool) {
  // The data path (issue 5) provides ingest and fusion; until then there is nothing to measure.
  std::cerr << "meshsense-ping: --pipeline needs meshsense-ingest and meshsense-fusion, which this "
               "build does not have yet\n";
  return 3;
}

}  // namespace meshsense::ping
