#include "tests/integration/gateway/sim_harness.h"

#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace meshsense::testing {

using nlohmann::json;

uint32_t GatewayTestDomain() {
  // Fast DDS maps domains 0..232 to UDP ports; keep away from 0 (the default) and spread by pid.
  return 1 + static_cast<uint32_t>(getpid() * 7919u) % 231;
}

TruthLog TruthLog::Read(const std::string& path, uint32_t aircraft) {
  TruthLog t;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    json j;
    try {
      j = json::parse(line);
    } catch (const std::exception&) {
      continue;  // a line being written when we read
    }
    const std::string type = j.value("type", "");
    if (type == "scenario") {
      t.start_ns = j["start_ns"].get<int64_t>();
    } else if (type == "state") {
      for (const auto& a : j["aircraft"]) {
        if (a["id"].get<uint32_t>() != aircraft) continue;
        t.states.push_back({j["t_ns"].get<int64_t>(), a["x"], a["y"], a["z"], a["psi"], a["u"],
                            a["mode"].get<std::string>()});
      }
    } else if (type == "mode") {
      if (j["aircraft"].get<uint32_t>() != aircraft) continue;
      t.modes.push_back({j["t_ns"].get<int64_t>(), aircraft, j["from"], j["to"], j["why"],
                         j["last_setpoint_ns"].get<int64_t>()});
    } else if (type == "summary") {
      t.summary = true;
      for (const auto& a : j["aircraft"])
        if (a["id"].get<uint32_t>() == aircraft) t.receiver_lines = a["receiver_lines"];
    }
  }
  return t;
}

std::optional<TruthState> TruthLog::At(int64_t t) const {
  for (size_t i = 1; i < states.size(); ++i) {
    if (states[i].t_ns < t) continue;
    const TruthState& a = states[i - 1];
    const TruthState& b = states[i];
    if (t < a.t_ns) return std::nullopt;
    const double f = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
    TruthState s = a;
    s.t_ns = t;
    s.x = a.x + f * (b.x - a.x);
    s.y = a.y + f * (b.y - a.y);
    s.z = a.z + f * (b.z - a.z);
    return s;
  }
  return std::nullopt;
}

Circle FitCircle(const std::vector<std::pair<double, double>>& pts) {
  // x^2 + y^2 + D x + E y + F = 0 in least squares.
  Eigen::MatrixXd A(static_cast<Eigen::Index>(pts.size()), 3);
  Eigen::VectorXd b(static_cast<Eigen::Index>(pts.size()));
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    A(k, 0) = pts[i].first;
    A(k, 1) = pts[i].second;
    A(k, 2) = 1;
    b(k) = -(pts[i].first * pts[i].first + pts[i].second * pts[i].second);
  }
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
  Circle c;
  c.cx = -s(0) / 2;
  c.cy = -s(1) / 2;
  c.r = std::sqrt(c.cx * c.cx + c.cy * c.cy - s(2));
  double sum = 0;
  for (const auto& [x, y] : pts) sum += std::pow(std::hypot(x - c.cx, y - c.cy) - c.r, 2);
  c.rms_residual = std::sqrt(sum / static_cast<double>(pts.size()));
  return c;
}

msg::Plan MakePlan(uint32_t vehicle, uint32_t epoch, int64_t start_ns, double dt,
                   const std::vector<double>& rates) {
  msg::Plan p;
  p.vehicle_id(vehicle);
  p.node_id(vehicle);
  p.epoch(epoch);
  p.stamp_ns(start_ns);
  p.start_ns(start_ns);
  p.dt_s(dt);
  p.turn_rates(rates);
  p.speed_mps(18);
  p.altitude_m(100);
  p.priority(1);
  return p;
}

namespace {
dds::DdsOptions Options(uint32_t domain) {
  dds::DdsOptions o;
  o.domain_id = domain;
  return o;
}
}  // namespace

SimHarness::SimHarness(const std::string& tag)
    : dir(MakeTempDir(tag)),
      run_dir(dir + "/run"),
      domain(GatewayTestDomain()),
      participant_(Options(domain)),
      plans_(participant_, dds::EndpointOptions::AsNode(1)),  // as aircraft 1's planner
      states_(participant_),
      clock_reader_(participant_),
      states_waiter_(states_.data_condition()),
      clock_waiter_(clock_reader_.data_condition()) {}

SimHarness::~SimHarness() {
  for (auto* p : {gateway.get(), sim.get()}) {
    if (p && p->Running()) {
      p->Signal(SIGTERM);
      p->Wait(3);
    }
  }
}

std::string SimHarness::CommonYaml() const {
  return "health_period_s: 0.2\ndds:\n  domain_id: " + std::to_string(domain) + "\n";
}

void SimHarness::StartSim(const std::string& scenario_yaml, double speed, double duration_s) {
  const std::string scenario = dir + "/scenario.yaml";
  std::ofstream(scenario) << scenario_yaml;
  const std::string config = dir + "/sim.yaml";
  std::ofstream(config) << CommonYaml();
  std::ostringstream sp, du;
  sp << speed;
  du << duration_s;
  sim = std::make_unique<Process>(
      std::vector<std::string>{BinDir() + "/meshsense-sim", "--config", config, "--scenario",
                               scenario, "--speed", sp.str(), "--duration", du.str(), "--run-dir",
                               run_dir},
      std::map<std::string, std::string>{{"NOTIFY_SOCKET", sim_notify_.path()}});
  if (!sim_notify_.WaitFor("READY=1", 30))
    throw std::runtime_error("meshsense-sim not READY: " + sim->Stderr());
}

void SimHarness::StartGateway(const std::string& protocol) {
  // The sim says how to drive its aircraft: endpoints.json carries each one's gateway: section
  // (JSON is YAML).
  json endpoints = json::parse(std::ifstream(run_dir + "/endpoints.json"));
  const json& gw = endpoints["aircraft"][0]["gateway"];
  if (gw["autopilot"] != protocol)
    throw std::runtime_error("the scenario's aircraft 1 is not on " + protocol);
  const std::string config = dir + "/gateway.yaml";
  std::ofstream(config) << CommonYaml() << "node_id: 1\nclock: sim\ngateway: " << gw.dump() << "\n";
  gw_notify_ = std::make_unique<NotifySocket>();
  gateway = std::make_unique<Process>(
      std::vector<std::string>{BinDir() + "/meshsense-gateway", "--config", config},
      std::map<std::string, std::string>{{"NOTIFY_SOCKET", gw_notify_->path()}});
  if (!gw_notify_->WaitFor("READY=1", 30))
    throw std::runtime_error("meshsense-gateway not READY: " + gateway->Stderr());
}

void SimHarness::KillGateway() {
  gateway->Signal(SIGKILL);
  gateway->Wait(5);
}

std::optional<int> SimHarness::WaitSim(double timeout_s) { return sim->Wait(timeout_s); }

bool SimHarness::NextClockSample(double timeout_s) {
  const double deadline = NowS() + timeout_s;
  while (NowS() < deadline) {
    msg::SimClock c;
    bool got = false;
    while (clock_reader_.Take(c)) {
      clock_.Update(c.sim_ns(), c.speed(), c.running(), SteadyNowNs());
      got = true;
    }
    if (got) return true;
    clock_waiter_.Wait(std::max(0.01, deadline - NowS()));
  }
  return false;
}

bool SimHarness::WaitSimTime(int64_t t_ns, double timeout_s) {
  const double deadline = NowS() + timeout_s;
  while (SimNow() < t_ns) {
    if (NowS() > deadline) return false;
    NextClockSample(std::max(0.01, deadline - NowS()));
  }
  return true;
}

std::string SimHarness::Diagnostics() const {
  std::string s;
  if (sim) s += "--- sim stderr ---\n" + sim->Stderr();
  if (gateway) s += "--- gateway stderr ---\n" + gateway->Stderr();
  return s;
}

}  // namespace meshsense::testing
