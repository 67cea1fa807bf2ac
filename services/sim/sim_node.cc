#include "services/sim/sim_endpoint.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "common/models/link.h"
#include "common/util/address.h"
#include "common/util/thread.h"

namespace meshsense::sim {

namespace can = protocol::can;
using nlohmann::json;

namespace {

msg::FlightMode ToFlightMode(ApState s) {
  switch (s) {
    case ApState::kOffboard:
      return msg::MODE_OFFBOARD;
    case ApState::kLoiter:
      return msg::MODE_LOITER;
    case ApState::kFailsafe:
      return msg::MODE_FAILSAFE;
    case ApState::kCruise:
      return msg::MODE_UNKNOWN;
  }
  return msg::MODE_UNKNOWN;
}

std::string Abs(const std::string& p) {
  return std::filesystem::absolute(std::filesystem::path(p)).lexically_normal().string();
}

}  // namespace

SimNode::SimNode(Service& s, const SimFlags& flags)
    : s_(s), flags_(flags), clock_writer_(s.participant()) {
  // --udp-host may name the subnet this host's address is in (docs/deployment.md, "Addresses by
  // subnet"): the UDP autopilots bind to that address, and the run directory says which.
  if (auto net = ParseSubnet(flags_.udp_host)) {
    const std::string address = AddressIn(*net, LocalIpv4Addresses());
    if (address.empty())
      throw std::runtime_error("--udp-host " + flags_.udp_host + ": no address of this host in it");
    flags_.udp_host = address;
  }
  const Config& c = s.section();
  if (c.Get<bool>("publish_truth", true)) {
    try {
      truth_writer_ = std::make_unique<dds::Writer<msg::VehicleState>>(
          s.participant(), dds::EndpointOptions{kSimTruthTopic, "VehicleState", ""});
    } catch (const std::exception& e) {
      // DDS Security may grant the simulator SimClock only: the truth log still has it all.
      spdlog::warn("not publishing {}: {}", kSimTruthTopic, e.what());
    }
  }
  std::string scenario_path = c.Get<std::string>("scenario", "");
  speed_ = c.GetInRange<double>("speed", 1.0, 0.01, 1000.0);
  run_dir_ = c.Get<std::string>("run_dir", "");
  truth_path_ = c.Get<std::string>("truth_log", "");
  if (!flags.scenario.empty()) scenario_path = flags.scenario;
  if (flags.speed > 0) speed_ = flags.speed;
  if (!flags.run_dir.empty()) run_dir_ = flags.run_dir;
  if (!flags.truth_log.empty()) truth_path_ = flags.truth_log;
  scenario_ = scenario_path.empty() ? Scenario::Builtin() : Scenario::Load(scenario_path);
  if (flags.duration_s > 0) scenario_.duration_s = flags.duration_s;
  if (flags.seed >= 0) scenario_.seed = static_cast<uint64_t>(flags.seed);
  // Every key is read: reject typos now, before anything is created or logged.
  s.config().Finish();
  if (run_dir_.empty())
    run_dir_ = "/tmp/meshsense-sim-" + std::to_string(s.node_id()) + "-" + std::to_string(getpid());
  run_dir_ = Abs(run_dir_);
  std::error_code ec;
  std::filesystem::create_directories(run_dir_, ec);
  if (ec)
    throw std::runtime_error("cannot create the run directory " + run_dir_ + ": " + ec.message());
  if (truth_path_.empty()) truth_path_ = run_dir_ + "/truth.jsonl";
  truth_ = std::fopen(truth_path_.c_str(), "w");
  if (!truth_) throw std::runtime_error("cannot write the truth log " + truth_path_);

  int64_t start = flags.start_ns;
  if (start <= 0) start = WallNowNs() / 1'000'000'000 * 1'000'000'000;
  frame_ = protocol::LocalFrame(scenario_.origin);
  world_ = std::make_unique<World>(scenario_, start);
  for (size_t i = 0; i < scenario_.aircraft.size(); ++i) {
    auto e = std::make_unique<Endpoint>();
    e->index = i;
    e->spec = &scenario_.aircraft[i];
    SetUpEndpoint(*e);
    endpoints_.push_back(std::move(e));
  }
  WriteEndpoints();

  json header = {{"type", "scenario"},
                 {"name", scenario_.name},
                 {"file", scenario_.file},
                 {"seed", scenario_.seed},
                 {"speed", speed_},
                 {"start_ns", start},
                 {"duration_s", scenario_.duration_s},
                 {"physics_dt_s", scenario_.physics_dt_s},
                 {"origin",
                  {{"lat_deg", scenario_.origin.lat_deg},
                   {"lon_deg", scenario_.origin.lon_deg},
                   {"alt_m", scenario_.origin.alt_m}}},
                 {"base", {scenario_.base.x(), scenario_.base.y(), scenario_.base.z()}},
                 {"link",
                  {{"model", scenario_.link_model},
                   {"center_m", scenario_.link.center_m},
                   {"width_m", scenario_.link.width_m},
                   {"offset", scenario_.link.offset},
                   {"radius_m", scenario_.link.disc_radius_m}}},
                 {"sigma_db", scenario_.sigma_db},
                 {"listen_radius_m", scenario_.listen_radius_m},
                 {"offboard_timeout_s", scenario_.autopilot.offboard_timeout_s}};
  for (const auto& e : scenario_.emitters)
    header["emitters"].push_back({{"id", e.id},
                                  {"x", e.x_m},
                                  {"y", e.y_m},
                                  {"z", e.z_m},
                                  {"kappa", e.kappa},
                                  {"alpha", e.alpha},
                                  {"beacon_hz", e.beacon_hz},
                                  {"wifi_mac", e.wifi_mac}});
  for (const auto& ep : endpoints_) {
    const AircraftSpec& a = *ep->spec;
    header["aircraft"].push_back({{"id", a.id},
                                  {"airframe", a.airframe.name},
                                  {"v0_mps", a.airframe.v0_mps},
                                  {"omega_max_rps", a.airframe.omega_max_rps},
                                  {"altitude_m", a.altitude_m},
                                  {"autopilot", a.autopilot},
                                  {"priority", a.priority},
                                  {"autopilot_path", ep->autopilot_path},
                                  {"receiver_path", ep->receiver_path}});
  }
  LogJson(header.dump());

  for (const char* c2 :
       {"steps", "slips", "receiver_lines", "receiver_dropped", "receiver_unread_dropped",
        "telemetry_dropped", "setpoints_refused", "gateway_connections"})
    s.health().Counter(c2);
  spdlog::info("scenario '{}' ({} aircraft, {} emitters), speed {}x, {} s; run dir {}",
               scenario_.name, scenario_.aircraft.size(), scenario_.emitters.size(), speed_,
               scenario_.duration_s, run_dir_);
  thread_ = StartThread("sim", ThreadPolicy::kExit, [this] { Run(); });
}

SimNode::~SimNode() {
  Shutdown();
  if (truth_) std::fclose(truth_);
}

void SimNode::Shutdown() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  if (truth_) std::fflush(truth_);
}

void SimNode::LogJson(const std::string& line) {
  if (!truth_) return;
  std::fputs(line.c_str(), truth_);
  std::fputc('\n', truth_);
  std::fflush(truth_);
}

void SimNode::PublishClock(bool running) {
  const int64_t steady = SteadyNowNs();
  int64_t sim = anchor_sim_ns_ +
                static_cast<int64_t>(static_cast<double>(steady - anchor_steady_ns_) * speed_);
  // Never ahead of the next step, never behind the last.
  const int64_t dt = static_cast<int64_t>(scenario_.physics_dt_s * 1e9);
  sim = std::clamp(sim, world_->now_ns(), world_->now_ns() + dt);
  if (!running) sim = world_->now_ns();
  msg::SimClock c;
  c.sim_ns(sim);
  c.wall_ns(WallNowNs());
  c.speed(speed_);
  c.running(running);
  clock_writer_.Write(c);
}

void SimNode::PublishTruth(size_t i) {
  if (!truth_writer_) return;
  const auto& ap = world_->autopilot(i);
  msg::VehicleState v;
  v.vehicle_id(endpoints_[i]->spec->id);
  v.stamp_ns(world_->now_ns());
  v.node_id(s_.node_id());
  v.x_m(ap.pose().x_m);
  v.y_m(ap.pose().y_m);
  v.z_m(ap.altitude_m());
  v.psi_rad(ap.pose().psi_rad);
  v.speed_mps(ap.airspeed_mps());
  v.turn_rate_rps(ap.turn_rate_rps());
  v.roll_rad(ap.bank_rad());
  v.mode(ToFlightMode(ap.state()));
  v.plan_epoch(0);
  truth_writer_->Write(v);
}

void SimNode::AfterStep() {
  const int64_t now = world_->now_ns();
  const bool telemetry = now >= next_telemetry_ns_;
  const bool heartbeat = now >= next_heartbeat_ns_;
  if (telemetry) next_telemetry_ns_ += static_cast<int64_t>(1e9 / scenario_.telemetry_hz);
  if (heartbeat) next_heartbeat_ns_ += 1'000'000'000;
  for (size_t i = 0; i < endpoints_.size(); ++i) {
    Endpoint& e = *endpoints_[i];
    // Mode changes: truth log event and an immediate truth sample.
    for (const auto& t : world_->autopilot(i).TakeTransitions()) {
      LogJson(json({{"type", "mode"},
                    {"t_ns", t.t_ns},
                    {"aircraft", e.spec->id},
                    {"from", StateName(t.from)},
                    {"to", StateName(t.to)},
                    {"last_setpoint_ns", t.last_setpoint_ns},
                    {"why", t.why}})
                  .dump());
      spdlog::info("aircraft {}: {} -> {} ({})", e.spec->id, StateName(t.from), StateName(t.to),
                   t.why);
      PublishTruth(i);
    }
    if (telemetry || heartbeat) {
      if (e.mav) {
        std::vector<uint8_t> out;
        e.mav->Telemetry(now, heartbeat, &out);
        SendBytes(e, out);
      } else {
        std::vector<can::CanFrame> out;
        e.canserver->Telemetry(now, heartbeat, &out);
        SendFrames(e, out);
      }
    }
    const bool receivers_on =
        flags_.receivers_off_after_s < 0 ||
        now < world_->start_ns() + static_cast<int64_t>(flags_.receivers_off_after_s * 1e9);
    for (const auto& line : world_->TakeReceiverLines(i)) {
      if (!receivers_on) continue;  // the flight is over: beacons are no longer heard
      const ssize_t w = ::write(e.rx.master, line.text.data(), line.text.size());
      if (w > 0) e.rx_backlog.written += static_cast<uint64_t>(w);
      if (w != static_cast<ssize_t>(line.text.size())) {
        // Nobody is reading: drop the stale backlog so that a reader opening the line later
        // starts with fresh lines.
        tcflush(e.rx.slave, TCIFLUSH);
        ++e.rx_dropped;
        s_.health().Counter("receiver_dropped")++;
      } else {
        s_.health().Counter("receiver_lines")++;
      }
    }
  }
  if (now >= next_truth_ns_) {
    next_truth_ns_ += static_cast<int64_t>(1e9 / scenario_.truth_hz);
    json st = {{"type", "state"}, {"t_ns", now}};
    for (size_t i = 0; i < endpoints_.size(); ++i) {
      const auto& ap = world_->autopilot(i);
      st["aircraft"].push_back({{"id", endpoints_[i]->spec->id},
                                {"x", ap.pose().x_m},
                                {"y", ap.pose().y_m},
                                {"z", ap.altitude_m()},
                                {"psi", ap.pose().psi_rad},
                                {"u", ap.turn_rate_rps()},
                                {"mode", StateName(ap.state())}});
      PublishTruth(i);
    }
    LogJson(st.dump());
  }
  if (now >= next_links_ns_) {
    // Truth delivery probabilities to the base (direct and best route), once a second.
    next_links_ns_ += 1'000'000'000;
    const size_t n = endpoints_.size();
    if (n + 1 <= static_cast<size_t>(models::RouteSolver::kMaxNodes)) {
      std::vector<Eigen::Vector3d> pos = {scenario_.base};
      for (size_t i = 0; i < n; ++i) {
        const auto& ap = world_->autopilot(i);
        pos.emplace_back(ap.pose().x_m, ap.pose().y_m, ap.altitude_m());
      }
      models::RouteSolver::Result best, direct;
      models::RouteSolver::Solve(pos.data(), static_cast<int>(pos.size()), scenario_.link, &best);
      models::RouteSolver::SolveDirect(pos.data(), static_cast<int>(pos.size()), scenario_.link,
                                       &direct);
      json l = {{"type", "links"}, {"t_ns", now}};
      for (size_t i = 0; i < n; ++i) {
        l["beta"].push_back(best.beta[i + 1]);
        l["direct"].push_back(direct.beta[i + 1]);
        l["via"].push_back(best.via[i + 1]);
      }
      LogJson(l.dump());
    }
  }
}

void SimNode::Finish() {
  finished_ = true;
  for (int i = 0; i < 3; ++i) PublishClock(false);
  json sum = {{"type", "summary"},
              {"t_ns", world_->now_ns()},
              {"elapsed_s", world_->elapsed_s()},
              {"steps", steps_},
              {"slips", slips_}};
  for (size_t i = 0; i < endpoints_.size(); ++i) {
    const Endpoint& e = *endpoints_[i];
    const auto& ap = world_->autopilot(i);
    json a = {{"id", e.spec->id},
              {"receiver_lines", world_->lines_produced(i)},
              {"receiver_dropped", e.rx_dropped},
              {"setpoints_valid", ap.setpoints_valid()},
              {"setpoints_refused", ap.setpoints_refused()},
              {"final_mode", StateName(ap.state())}};
    if (e.mav) {
      a["mavlink_crc_errors"] = e.mav->stats().crc_errors;
      a["mavlink_frames"] = e.mav->stats().frames;
      a["autopilot_commands"] = e.mav->commands();
    } else {
      a["can_decode_errors"] = e.canserver->decode_errors();
      a["can_command_seq_gaps"] = e.canserver->command_seq_gaps();
    }
    sum["aircraft"].push_back(a);
  }
  LogJson(sum.dump());
  spdlog::info("scenario '{}' finished after {:.1f} s of sim time ({} slips)", scenario_.name,
               world_->elapsed_s(), slips_);
  s_.loop().Stop();
}

void SimNode::Run() {
  const int64_t dt_ns = static_cast<int64_t>(std::llround(scenario_.physics_dt_s * 1e9));
  const int64_t max_lag_ns = 250'000'000;  // wall: beyond this, time slips instead of bursting
  // Held at the start: the clock is published (not running) and nothing moves until the file
  // appears.
  while (!flags_.hold_until.empty() && !stop_.load() &&
         !std::filesystem::exists(flags_.hold_until)) {
    PublishClock(false);
    Poll(50'000'000);
  }
  anchor_steady_ns_ = SteadyNowNs();
  anchor_sim_ns_ = world_->now_ns();
  next_telemetry_ns_ = next_heartbeat_ns_ = next_truth_ns_ = next_links_ns_ = world_->now_ns();
  next_clock_steady_ns_ = anchor_steady_ns_;
  int64_t next_backlog_check_ns = anchor_steady_ns_ + 1'000'000'000;
  PublishClock(true);
  const int64_t end_ns = world_->start_ns() + static_cast<int64_t>(scenario_.duration_s * 1e9);
  while (!stop_.load() && !finished_) {
    const int64_t due =
        anchor_steady_ns_ +
        static_cast<int64_t>(static_cast<double>(world_->now_ns() + dt_ns - anchor_sim_ns_) /
                             speed_);
    int64_t now = SteadyNowNs();
    const int64_t wait = std::min(due, next_clock_steady_ns_) - now;
    Poll(std::clamp<int64_t>(wait, 0, 20'000'000));
    now = SteadyNowNs();
    int burst = 0;
    while (!finished_ &&
           SteadyNowNs() >=
               anchor_steady_ns_ +
                   static_cast<int64_t>(
                       static_cast<double>(world_->now_ns() + dt_ns - anchor_sim_ns_) / speed_)) {
      world_->Step();
      ++steps_;
      AfterStep();
      if (world_->now_ns() >= end_ns) {
        Finish();
        break;
      }
      if (++burst >= 8) Poll(0);  // keep reading the gateways while catching up
      if (burst >= 8) burst = 0;
      const int64_t lag =
          SteadyNowNs() -
          (anchor_steady_ns_ +
           static_cast<int64_t>(static_cast<double>(world_->now_ns() - anchor_sim_ns_) / speed_));
      if (lag > max_lag_ns) {
        ++slips_;
        s_.health().Counter("slips")++;
        anchor_steady_ns_ = SteadyNowNs();
        anchor_sim_ns_ = world_->now_ns();
        break;
      }
    }
    s_.health().Set("steps", steps_);
    if (SteadyNowNs() >= next_backlog_check_ns) {
      next_backlog_check_ns = SteadyNowNs() + 1'000'000'000;
      for (auto& e : endpoints_) {
        if (e->rx_backlog.Check(e->rx.slave)) s_.health().Counter("receiver_unread_dropped")++;
        if (e->pty.slave >= 0) e->ap_backlog.Check(e->pty.slave);
      }
    }
    if (!finished_ && SteadyNowNs() >= next_clock_steady_ns_) {
      PublishClock(true);
      next_clock_steady_ns_ += 50'000'000;
      if (next_clock_steady_ns_ < SteadyNowNs()) next_clock_steady_ns_ = SteadyNowNs() + 50'000'000;
    }
  }
  if (!finished_) Finish();  // stopped by a signal: the truth log still gets its summary
  uint64_t refused = 0;
  for (size_t i = 0; i < endpoints_.size(); ++i)
    refused += world_->autopilot(i).setpoints_refused();
  s_.health().Set("setpoints_refused", refused);
}

}  // namespace meshsense::sim
