#pragma once
// meshsense-ping --pipeline: serial line -> ingest -> fusion -> TargetEstimate, real processes.

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

namespace meshsense::ping {

struct PipelineOptions {
  double rate_hz = 0;  ///< lines per second written to the pseudo-terminal (0: as fast as possible)
};

void AddPipelineFlags(CLI::App& app, PipelineOptions& o);
int RunPipeline(uint64_t samples, const PipelineOptions& o, bool json_out);

}  // namespace meshsense::ping
