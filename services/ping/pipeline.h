#pragma once
// meshsense-ping --pipeline: serial line -> ingest -> fusion -> TargetEstimate, real processes.

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

namespace meshsense::ping {

struct PipelineOptions {
  /// Lines per second of the latency phase (0: as fast as possible). The throughput phase always
  /// writes as fast as the pseudo-terminal takes lines.
  double rate_hz = 2000;
  int emitters = 4;      ///< emitters the lines cycle through
  std::string keep_dir;  ///< keep configs, journals and logs here (empty: a temporary directory)
  bool udp = false;      ///< DDS over UDP too (dds.udp); by default shared memory only
};

void AddPipelineFlags(CLI::App& app, PipelineOptions& o);
int RunPipeline(uint64_t samples, const PipelineOptions& o, bool json_out);

}  // namespace meshsense::ping
