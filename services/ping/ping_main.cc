// meshsense-ping: middleware measurements between real processes.
//   meshsense-ping --samples N --json            VehicleState round trips, our layer vs plain Fast
//   DDS meshsense-ping --pipeline --samples N --json serial line -> ingest -> fusion ->
//   TargetEstimate

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "common/util/units.h"
#include "latency.h"
#include "pipeline.h"

extern char** environ;

namespace meshsense::ping {
namespace {

const char* Name(Layer l) { return l == Layer::kOurs ? "ours" : "raw"; }
const char* Name(Style s) { return s == Style::kWaitSet ? "waitset" : "listener"; }

pid_t SpawnEcho(Layer layer, Style style, const Endpoints& e, uint64_t count) {
  std::vector<std::string> args = {"/proc/self/exe",  "--echo",
                                   "--layer",         Name(layer),
                                   "--style",         Name(style),
                                   "--request-topic", e.request_topic,
                                   "--reply-topic",   e.reply_topic,
                                   "--transport",     !e.udp ? "shm" : (e.shm ? "default" : "udp"),
                                   "--samples",       std::to_string(count)};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error("cannot start the echo process");
  return pid;
}

int Reap(pid_t pid) {
  for (int i = 0; i < 300; ++i) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return status;
    usleep(10'000);
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

int RunLatency(uint64_t samples, const std::string& transport, int rounds, bool json_out) {
  struct Acc {
    std::vector<double> us;
    uint64_t lost = 0;
  };
  Acc acc[2][2];  // [style][layer]
  const uint64_t per_round = std::max<uint64_t>(
      1, (samples + static_cast<uint64_t>(rounds) - 1) / static_cast<uint64_t>(rounds));
  const uint64_t warmup = std::min<uint64_t>(500, per_round / 5 + 20);
  int run = 0;
  for (int round = 0; round < rounds; ++round) {
    for (Style style : {Style::kWaitSet, Style::kListener}) {
      // Alternate which layer goes first so neither always runs on a warmer machine.
      std::vector<Layer> order = (round % 2 == 0) ? std::vector<Layer>{Layer::kRaw, Layer::kOurs}
                                                  : std::vector<Layer>{Layer::kOurs, Layer::kRaw};
      for (Layer layer : order) {
        Endpoints e;
        e.shm = transport != "udp";
        e.udp = transport != "shm";
        e.request_topic =
            "meshsense_ping_req_" + std::to_string(getpid()) + "_" + std::to_string(run);
        e.reply_topic =
            "meshsense_ping_rep_" + std::to_string(getpid()) + "_" + std::to_string(run);
        ++run;
        std::fprintf(stderr, "ping: round %d/%d, %s, %s, %lu samples\n", round + 1, rounds,
                     Name(layer), Name(style), static_cast<unsigned long>(per_round));
        pid_t child = SpawnEcho(layer, style, e, per_round + warmup);
        RoundTripResult r;
        try {
          r = RunDriver(layer, style, e, per_round, warmup);
        } catch (...) {
          kill(child, SIGKILL);
          Reap(child);
          throw;
        }
        Reap(child);
        auto& a = acc[style == Style::kWaitSet ? 0 : 1][layer == Layer::kOurs ? 0 : 1];
        a.us.insert(a.us.end(), r.one_way_us.begin(), r.one_way_us.end());
        a.lost += r.lost;
      }
    }
  }
  nlohmann::json out;
  auto stats = [](const Acc& a) {
    return nlohmann::json{{"p50_us", Percentile(a.us, 0.50)},
                          {"p90_us", Percentile(a.us, 0.90)},
                          {"p99_us", Percentile(a.us, 0.99)},
                          {"samples", a.us.size()},
                          {"lost", a.lost}};
  };
  out["samples"] = acc[0][0].us.size();
  out["transport"] = transport;
  out["style"] = "waitset";
  out["ours"] = stats(acc[0][0]);
  out["raw"] = stats(acc[0][1]);
  out["styles"]["waitset"] = {{"ours", stats(acc[0][0])}, {"raw", stats(acc[0][1])}};
  out["styles"]["listener"] = {{"ours", stats(acc[1][0])}, {"raw", stats(acc[1][1])}};
  out["overhead_p50_pct"] = {
      {"waitset",
       100.0 *
           (Percentile(acc[0][0].us, 0.5) / std::max(1e-9, Percentile(acc[0][1].us, 0.5)) - 1.0)},
      {"listener",
       100.0 *
           (Percentile(acc[1][0].us, 0.5) / std::max(1e-9, Percentile(acc[1][1].us, 0.5)) - 1.0)}};
  if (json_out) {
    std::cout << out.dump(2) << std::endl;
  } else {
    for (const char* st : {"waitset", "listener"})
      for (const char* l : {"ours", "raw"})
        std::printf("%-8s %-4s one-way p50 %8.1f us  p99 %8.1f us  (%lu samples, %lu lost)\n", st,
                    l, out["styles"][st][l]["p50_us"].get<double>(),
                    out["styles"][st][l]["p99_us"].get<double>(),
                    out["styles"][st][l]["samples"].get<unsigned long>(),
                    out["styles"][st][l]["lost"].get<unsigned long>());
  }
  return 0;
}

}  // namespace
}  // namespace meshsense::ping

int main(int argc, char** argv) {
  using namespace meshsense::ping;
  CLI::App app{"meshsense middleware measurements between real processes", "meshsense-ping"};
  uint64_t samples = 5000;
  bool json_out = false, pipeline = false, echo = false;
  std::string layer = "ours", style = "waitset", transport = "default", req, rep;
  int rounds = 6;
  PipelineOptions popts;
  app.add_option("--samples", samples, "measured samples (round trips, or lines with --pipeline)");
  app.add_flag("--json", json_out, "print one JSON object on stdout");
  app.add_flag("--pipeline", pipeline, "measure serial line -> ingest -> fusion -> estimate");
  app.add_option("--transport", transport,
                 "default (the QoS profile: shared memory + UDP loopback; Fast DDS 2.9 then "
                 "carries the data "
                 "over UDP), shm (shared memory only) or udp (UDP only)")
      ->check(CLI::IsMember({"default", "shm", "udp"}));
  app.add_option("--rounds", rounds, "alternating rounds per layer and style")
      ->check(CLI::Range(1, 20));
  AddPipelineFlags(app, popts);
  auto* e = app.add_flag("--echo", echo, "internal: run the echo side")->group("");
  app.add_option("--layer", layer)->group("")->needs(e)->check(CLI::IsMember({"ours", "raw"}));
  app.add_option("--style", style)
      ->group("")
      ->needs(e)
      ->check(CLI::IsMember({"waitset", "listener"}));
  app.add_option("--request-topic", req)->group("")->needs(e);
  app.add_option("--reply-topic", rep)->group("")->needs(e);
  CLI11_PARSE(app, argc, argv);
  try {
    if (echo) {
      Endpoints ep{req, rep, transport != "udp", transport != "shm"};
      return RunEcho(layer == "ours" ? Layer::kOurs : Layer::kRaw,
                     style == "waitset" ? Style::kWaitSet : Style::kListener, ep, samples, 10.0);
    }
    if (pipeline) return RunPipeline(samples, popts, json_out);
    return RunLatency(samples, transport, rounds, json_out);
  } catch (const std::exception& ex) {
    std::cerr << "meshsense-ping: error: " << ex.what() << std::endl;
    return 1;
  }
}
