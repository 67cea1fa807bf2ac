#include "linkmon_node.h"

#include <sys/stat.h>

#include <cstdio>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "common/mesh/batman.h"

namespace meshsense::linkmon {

namespace {
Eigen::Vector3d Vec(const std::vector<double>& v, const Config& c, const std::string& key) {
  if (v.size() != 3) c.Fail(key, "expected [x_m, y_m, z_m]");
  return {v[0], v[1], v[2]};
}

std::string Run(const std::string& command) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
  pclose(p);
  return out;
}
}  // namespace

LinkmonNode::LinkmonNode(Service& s)
    : s_(s),
      heartbeat_writer_(s.participant()),
      heartbeat_reader_(s.participant()),
      state_reader_(s.participant()),
      status_writer_(s.participant()) {
  const Config& c = s.section();
  LinkmonOptions o;
  o.node_id = s.node_id();
  o.vehicle_id = c.Get<uint32_t>("vehicle_id", s.node_id());
  o.static_position = Vec(c.GetList<double>("position", {0.0, 0.0, 2.0}), c, "position");
  o.limits = s.limits();
  period_s_ = c.GetInRange<double>("period_s", 1.0, 0.05, 60.0);
  window_s_ = c.GetInRange<double>("window_s", 10.0, 1.0, 3600.0);
  const double status_period = c.GetInRange<double>("status_period_s", 1.0, 0.1, 60.0);
  const std::string fit = c.GetChoice("fit", "auto", {"auto", "on", "off"});
  fit_enabled_ = fit == "on" || (fit == "auto" && s.node_id() == 0);
  const double fit_period = c.GetInRange<double>("fit_period_s", 10.0, 0.5, 3600.0);
  fit_min_ = c.GetInRange<uint64_t>("fit_min_observations", 200, 10, 100000000);
  prior_.center_sd_m = c.GetInRange<double>("prior.center_sd_m", prior_.center_sd_m, 1.0, 1e4);
  prior_.log_width_sd = c.GetInRange<double>("prior.log_width_sd", prior_.log_width_sd, 0.01, 10.0);
  prior_.offset_sd = c.GetInRange<double>("prior.offset_sd", prior_.offset_sd, 0.001, 1.0);
  batctl_ = c.Get<std::string>("batman.batctl", "batctl");
  batman_if_ = c.Get<std::string>("batman.interface", "bat0");
  const double batman_poll = c.GetInRange<double>("batman.poll_s", 5.0, 0.5, 600.0);
  for (const auto& m : c.Sections("batman.nodes"))
    batman_macs_[m.Require<std::string>("mac")] = m.Require<uint32_t>("node_id");

  o.window_s = window_s_;
  o.fit = fit_enabled_;
  core_ = std::make_unique<LinkmonCore>(std::move(o), s.health());
  if (fit_enabled_) {
    model_writer_ = std::make_unique<dds::Writer<msg::LinkModel>>(s.participant());
    s.loop().Every(s.clock(), fit_period, [this] { Fit(); });
  }
  s.loop().OnData(heartbeat_reader_, [this](const msg::Heartbeat& h, const auto& info) {
    if (h.node_id() == s_.node_id()) return;  // our own
    if (s_.Entitled(heartbeat_reader_.WriterNode(info), h.node_id(), "Heartbeat"))
      core_->OnHeartbeat(h, s_.ValidationNowNs());
  });
  s.loop().OnData(state_reader_, [this](const msg::VehicleState& v, const auto& info) {
    if (s_.Entitled(state_reader_.WriterNode(info), v.vehicle_id(), "VehicleState"))
      core_->OnVehicleState(v, s_.ValidationNowNs());
  });
  s.loop().Every(s.clock(), period_s_, [this] { SendHeartbeat(); });
  s.loop().Every(s.clock(), status_period, [this] { PublishStatus(); });
  if (std::filesystem::exists("/sys/class/net/" + batman_if_))
    s.loop().Every(s.clock(), batman_poll, [this] { PollBatman(); });
  s.health().Counter("heartbeats_sent");
}

void LinkmonNode::SendHeartbeat() {
  if (!s_.clock().Valid()) return;
  const Eigen::Vector3d p = core_->Position();
  msg::Heartbeat h;
  h.node_id(s_.node_id());
  h.seq(++seq_);
  h.stamp_ns(s_.clock().NowNs());
  h.x_m(static_cast<float>(p.x()));
  h.y_m(static_cast<float>(p.y()));
  h.z_m(static_cast<float>(p.z()));
  h.period_ms(static_cast<uint32_t>(period_s_ * 1000));
  if (heartbeat_writer_.Write(h)) s_.health().Counter("heartbeats_sent").fetch_add(1);
}

void LinkmonNode::PublishStatus() {
  const int64_t now = s_.clock().NowNs();
  const int64_t period_ns = static_cast<int64_t>(period_s_ * 1e9);
  for (const auto& [from, tracker] : core_->links()) {
    msg::LinkStatus st;
    st.from_node(from);
    st.to_node(s_.node_id());
    st.stamp_ns(now);
    st.delivery_ratio(tracker.Ratio(now, period_ns));
    st.samples(static_cast<uint32_t>(tracker.Expected(now, period_ns)));
    st.window_s(window_s_);
    st.distance_m(tracker.last_distance_m());
    auto tq = batman_tq_.find(from);
    st.batman_tq(tq == batman_tq_.end() ? -1.0 : tq->second);
    status_writer_.Write(st);
  }
}

void LinkmonNode::Fit() {
  const mesh::LinkFit fit = mesh::FitLinkModel(core_->observations(), prior_, fit_min_);
  msg::LinkModel m;
  m.node_id(s_.node_id());
  m.stamp_ns(s_.clock().NowNs());
  m.center_m(fit.model.center_m);
  m.width_m(fit.model.width_m);
  m.offset(fit.model.offset);
  m.source(fit.ok ? msg::LINK_FITTED : msg::LINK_PRIOR);
  m.observations(static_cast<uint32_t>(fit.observations));
  m.rmse(fit.rmse);
  m.log_likelihood(fit.log_likelihood);
  model_writer_->Write(m);
  s_.health().Set("fit_observations", fit.observations);
  if (fit.ok)
    spdlog::debug("link fit: center {:.0f} m width {:.0f} m offset {:.3f} ({} obs)",
                  fit.model.center_m, fit.model.width_m, fit.model.offset, fit.observations);
}

void LinkmonNode::PollBatman() {
  int bad = 0;
  auto table = mesh::ParseBatmanOriginators(
      Run(batctl_ + " meshif " + batman_if_ + " o -H 2>/dev/null"), &bad);
  if (bad > 0)
    s_.health().Reject("rejected_batman_lines", std::to_string(bad) + " unparsable batctl lines");
  for (const auto& [mac, o] : table) {
    auto node = batman_macs_.find(mac);
    if (node != batman_macs_.end()) batman_tq_[node->second] = o.tq / 255.0;
  }
}

}  // namespace meshsense::linkmon
