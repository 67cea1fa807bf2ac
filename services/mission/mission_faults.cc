#include "mission_internal.h"

namespace meshsense::mission {

void Mission::EndPartitionIfDue() {
  if (partitioned_ != 0 && obs_->sim_now_ns() >= partition_end_ns_) {
    EndPartition();
    UpdateMesh(false);
  }
}

void Mission::EndPartition() {
  fault_log_.push_back({{"t", static_cast<double>(obs_->sim_now_ns() - start_ns_) * 1e-9},
                        {"fault", disconnected_ ? "disconnect_end" : "partition_end"},
                        {"node", partitioned_}});
  if (disconnected_) {
    try {
      mesh_->SetLinkUp(partitioned_, true);
    } catch (const std::exception& e) {
      spdlog::error("reconnecting node {} failed: {}", partitioned_, e.what());
    }
  }
  // Recovered when fusion holds more of the aircraft's measurements than now (live or
  // backfilled: its data flows again), or holds all it took. An aircraft that flies out of
  // everyone's range after its links are back recovers in the drain, when every link is restored
  // (`recovered_in_drain`). One still waiting at the report did not recover.
  for (auto& p : pending_)
    if (p.node == partitioned_ && p.service.empty() && p.since_ns == 0) {
      p.since_ns = obs_->sim_now_ns();
      const auto d = obs_->Deliveries();
      auto it = d.find(p.node);
      p.baseline = it == d.end() ? 0 : it->second.held;
    }
  partitioned_ = 0;
  disconnected_ = false;
}

void Mission::WatchRecovery(size_t entry, uint32_t node, const std::string& service, bool server) {
  uint64_t base = service.empty() ? 0 : obs_->Instances(node, service);
  pending_.push_back({entry, node, service, base, service.empty() ? 0 : obs_->sim_now_ns()});
  pending_.back().server = server;
  if (ground_ && !service.empty() && !server)
    ground_pending_.push_back(
        {entry, node, service, ground_->Instances(node, service), obs_->sim_now_ns()});
}

void Mission::CheckRecoveries() {
  const int64_t now = obs_->sim_now_ns();
  // A killed service heard again by the ground station (ground_watch.h), from the kill.
  for (auto it = ground_pending_.begin(); it != ground_pending_.end();) {
    if (ground_->Instances(it->node, it->service) > it->baseline) {
      fault_log_[it->entry]["heard_at_ground_s"] = static_cast<double>(now - it->since_ns) * 1e-9;
      if (now >= start_ns_ + static_cast<int64_t>(duration_s_ * 1e9))
        fault_log_[it->entry]["heard_at_ground_in_drain"] = true;
      it = ground_pending_.erase(it);
    } else {
      ++it;
    }
  }
  std::map<uint32_t, DeliverySample> d;
  bool have_d = false;
  for (auto it = pending_.begin(); it != pending_.end();) {
    bool done = false;
    if (!it->service.empty()) {
      done = obs_->Instances(it->node, it->service) > it->baseline;
      if (done && it->server) {
        // A restarted server has reconnected once it knows every live participant: one client per
        // running process (its own process's included), the launcher's observer, and the other
        // server if it runs.
        uint64_t live = ground_ ? 2 : 1;  // the launcher's observer, and its ground watch
        for (const auto& n : sup_->Names()) live += sup_->Running(n);
        if (sup_->Running(it->node == 0 ? backup_name_ : primary_name_)) ++live;
        done = obs_->Counter(it->node, it->service, "server_participants") >= live;
      }
    } else if (it->since_ns > 0) {  // the partition or disconnect has ended
      if (!have_d) d = obs_->Deliveries(), have_d = true;
      auto x = d.find(it->node);
      const uint64_t taken = obs_->Counter(it->node, "ingest", "last_seq");
      done = x != d.end() &&
             (x->second.held > it->baseline || (x->second.held >= taken && x->second.missing == 0));
    }
    if (done) {
      auto& f = fault_log_[it->entry];
      f["recovered_s"] = static_cast<double>(now - it->since_ns) * 1e-9;
      // A Discovery Server's reconnection: from its restart (after the hold) to knowing everyone.
      if (f.value("fault", "") == "discovery")
        f["reconnect_s"] =
            std::max(0.0, f["recovered_s"].get<double>() - f.value("held_down_s", 0.0));
      if (now >= start_ns_ + static_cast<int64_t>(duration_s_ * 1e9))
        fault_log_[it->entry]["recovered_in_drain"] = true;
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
}

void Mission::InjectFault(std::mt19937_64& rng) {
  const double t = static_cast<double>(obs_->sim_now_ns() - start_ns_) * 1e-9;
  // The kinds that apply now: a partition needs the emulated mesh and none already on; a
  // `discovery` fault needs the Discovery Servers (the emulated mesh's default) and the primary up.
  // A disconnect takes an aircraft whose autopilot is not on the network (the sim's UDP
  // autopilot is physics, not radio, and would be cut with it).
  std::vector<uint32_t> wired;
  for (const auto& a : scenario_.aircraft)
    if (a.autopilot != "udp") wired.push_back(a.id);
  std::vector<std::string> kinds;
  for (const auto& k : f_.faults) {
    if (k == "kill") kinds.push_back(k);
    if (k == "partition" && mesh_ && partitioned_ == 0) kinds.push_back(k);
    if (k == "disconnect" && mesh_ && partitioned_ == 0 && !wired.empty()) kinds.push_back(k);
    if (k == "discovery" && servers_ && sup_->Running(primary_name_)) kinds.push_back(k);
  }
  if (kinds.empty()) return;
  const std::string kind = kinds[std::uniform_int_distribution<size_t>(0, kinds.size() - 1)(rng)];
  json entry = {{"t", t}, {"fault", kind}};
  if (kind == "discovery") {
    // The primary server down for 30 s of sim time: clients keep what they discovered and find
    // newcomers through the backup; recovered when the restarted primary knows as many
    // participants as before (docs/deployment.md "Discovery Server").
    const uint64_t knew = obs_->Counter(0, "discovery", "server_participants");
    sup_->HoldRestart(primary_name_, 30.0 / f_.speed);
    if (containers_) {
      entry["container"] = containers_->tag() + "-" + primary_name_;
      containers_->Kill(entry["container"]);
    } else {
      sup_->Kill(primary_name_, SIGKILL);
    }
    entry["process"] = primary_name_;
    entry["held_down_s"] = 30.0;
    entry["participants_known_before"] = knew;
    WatchRecovery(fault_log_.size(), 0, "discovery", /*server=*/true);
  } else if (kind == "kill") {
    auto names = sup_->Names();
    names.erase(std::remove(names.begin(), names.end(), "sim"), names.end());
    // The first kill takes a planner and keeps it down for 15 s, so the gateway's plan-ran-out
    // loiter is exercised in every soak; later ones any service, restarted with backoff.
    if (kills_ == 0) {
      std::vector<std::string> planners;
      for (const auto& n : names)
        if (n.size() > 8 && n.compare(n.size() - 8, 8, "-planner") == 0) planners.push_back(n);
      if (!planners.empty()) names = planners;
    }
    const std::string victim =
        names[std::uniform_int_distribution<size_t>(0, names.size() - 1)(rng)];
    if (kills_ == 0) {
      // Held down past the plan's horizon (10 s of sim time, and some), so its plan runs out.
      const double hold_wall_s = 15.0 / f_.speed;
      sup_->HoldRestart(victim, hold_wall_s);
      entry["held_down_s"] = 15.0;
    }
    if (containers_) {
      // A container kill: the engine SIGKILLs the service; its client exits and the supervisor
      // starts a new container, as an engine's restart policy would.
      entry["container"] = containers_->tag() + "-" + victim;
      containers_->Kill(entry["container"]);
    } else {
      sup_->Kill(victim, SIGKILL);
    }
    ++kills_;
    entry["process"] = victim;
    const auto& [node, service] = services_.at(victim);
    WatchRecovery(fault_log_.size(), node, service);
  } else {
    std::vector<uint32_t> ids;
    for (const auto& a : scenario_.aircraft) ids.push_back(a.id);
    if (kind == "disconnect") ids = wired;
    partitioned_ = ids[std::uniform_int_distribution<size_t>(0, ids.size() - 1)(rng)];
    const double len = std::uniform_real_distribution<double>(20.0, 40.0)(rng);
    partition_end_ns_ = obs_->sim_now_ns() + static_cast<int64_t>(len * 1e9);
    if (kind == "disconnect") {
      disconnected_ = true;
      try {
        mesh_->SetLinkUp(partitioned_, false);
      } catch (const std::exception& e) {
        spdlog::error("disconnecting node {} failed: {}", partitioned_, e.what());
      }
    }
    UpdateMesh(false);
    entry["node"] = partitioned_;
    entry["duration_s"] = len;
    WatchRecovery(fault_log_.size(), partitioned_, "");
  }
  ++faults_injected_;
  fault_log_.push_back(entry);
  spdlog::info("fault at t={:.0f} s: {}", t, entry.dump());
}

}  // namespace meshsense::mission
