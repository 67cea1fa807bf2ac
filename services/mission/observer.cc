#include "observer.h"

#include <algorithm>

#include "common/util/clock.h"

namespace meshsense::mission {

namespace {
dds::EndpointOptions TruthTopic() {
  dds::EndpointOptions o;
  o.topic = "SimTruth";
  o.profile = "VehicleState";
  return o;
}
}  // namespace

Observer::Observer(dds::Participant& p)
    : clock_(p),
      truth_reader_(p, TruthTopic()),
      estimates_reader_(p),
      links_reader_(p),
      plans_reader_(p),
      health_reader_(p),
      delivery_reader_(p) {
  delivery_reader_.SetListener([this](dds::Reader<msg::DeliveryReport>& r) {
    msg::DeliveryReport d;
    while (r.Take(d)) {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& v : d.vehicles())
        deliveries_[v.vehicle_id()] = {v.highest_seq(), v.held(),          v.live(),
                                       v.late(),        v.missing(),       v.no_pose(),
                                       v.invalid(),     v.lost_at_source()};
    }
  });
  clock_.SetListener([this](dds::Reader<msg::SimClock>& r) {
    msg::SimClock c;
    while (r.Take(c)) {
      std::lock_guard<std::mutex> lock(mutex_);
      sim_ns_ = std::max(sim_ns_, c.sim_ns());
      running_ = c.running();
    }
  });
  truth_reader_.SetListener([this](dds::Reader<msg::VehicleState>& r) {
    msg::VehicleState v;
    while (r.Take(v)) {
      std::lock_guard<std::mutex> lock(mutex_);
      truth_[v.vehicle_id()].push_back(
          {v.stamp_ns(), v.x_m(), v.y_m(), v.z_m(), v.psi_rad(), static_cast<int>(v.mode())});
    }
  });
  estimates_reader_.SetListener([this](dds::Reader<msg::TargetEstimate>& r) {
    msg::TargetEstimate e;
    while (r.Take(e)) {
      EstimateSample s;
      s.stamp_ns = e.stamp_ns();
      s.batch = e.estimator() == msg::ESTIMATOR_BATCH;
      for (int i = 0; i < 4; ++i) s.mean[i] = e.mean()[i];
      for (int i = 0; i < 16; ++i) s.cov(i / 4, i % 4) = e.covariance()[i];
      s.measurements = e.measurements();
      std::lock_guard<std::mutex> lock(mutex_);
      s.t_ns = sim_ns_;
      estimates_[e.emitter_id()].push_back(s);
    }
  });
  links_reader_.SetListener([this](dds::Reader<msg::LinkStatus>& r) {
    msg::LinkStatus l;
    while (r.Take(l)) {
      std::lock_guard<std::mutex> lock(mutex_);
      links_[{l.from_node(), l.to_node()}].push_back({sim_ns_, l.delivery_ratio(), l.distance_m()});
    }
  });
  plans_reader_.SetListener([this](dds::Reader<msg::Plan>& r) {
    msg::Plan m;
    while (r.Take(m)) {
      std::lock_guard<std::mutex> lock(mutex_);
      plans_[m.vehicle_id()].push_back({sim_ns_, m.epoch(), m.priority(), m.utility(),
                                        m.planning_time_s(), (m.flags() & 1) != 0});
    }
  });
  health_reader_.SetListener([this](dds::Reader<msg::ServiceHealth>& r) {
    msg::ServiceHealth h;
    while (r.Take(h)) {
      const std::pair<uint32_t, std::string> key{h.node_id(), std::string(h.service().c_str())};
      std::lock_guard<std::mutex> lock(mutex_);
      auto& m = health_[key];
      m.clear();
      auto& inst = instance_[key];  // one entry per process instance
      inst.Update(h.pid(), h.uptime_s(), static_cast<double>(SteadyNowNs()) * 1e-9);
      auto& per = by_pid_[key][inst.count];
      for (const auto& c : h.counters()) {
        const std::string name = c.name().c_str();
        m[name] = c.value();
        per[name] = c.value();
      }
      rss_[key].push_back(RssSample{sim_ns_, h.rss_bytes(), inst.count});
      if (key.second == "fusion") {
        auto it = per.find("batch_solve_us");
        if (it != per.end() && it->second > 0)
          solve_us_[key.first].emplace_back(sim_ns_, it->second);
      }
    }
  });
}

Observer::~Observer() {
  clock_.SetListener(nullptr);
  truth_reader_.SetListener(nullptr);
  estimates_reader_.SetListener(nullptr);
  links_reader_.SetListener(nullptr);
  plans_reader_.SetListener(nullptr);
  health_reader_.SetListener(nullptr);
  delivery_reader_.SetListener(nullptr);
}

std::map<uint32_t, DeliverySample> Observer::Deliveries() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return deliveries_;
}

int64_t Observer::sim_now_ns() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return sim_ns_;
}

bool Observer::sim_running() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_;
}

std::map<uint32_t, std::vector<TruthSample>> Observer::Truth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return truth_;
}

std::map<uint32_t, std::vector<EstimateSample>> Observer::Estimates() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return estimates_;
}

std::map<std::pair<uint32_t, uint32_t>, std::vector<LinkSample>> Observer::Links() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return links_;
}

std::map<uint32_t, std::vector<PlanSample>> Observer::Plans() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return plans_;
}

std::map<std::pair<uint32_t, std::string>, std::map<std::string, uint64_t>> Observer::Health()
    const {
  std::lock_guard<std::mutex> lock(mutex_);
  return health_;
}

std::map<std::pair<uint32_t, std::string>, MemoryStats> Observer::Memory(int64_t after_ns) const {
  constexpr double kInstanceWarmupH = 10.0 / 60.0;
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<std::pair<uint32_t, std::string>, MemoryStats> out;
  for (const auto& [key, series] : rss_) {
    MemoryStats m;
    std::map<uint32_t, std::vector<std::pair<double, double>>> by_instance;  // (h, MB)
    for (const auto& s : series) {
      if (s.t_ns < after_ns) continue;
      if (m.first == 0) m.first = s.bytes;
      m.max = std::max(m.max, s.bytes);
      by_instance[s.instance].emplace_back(s.t_ns / 3.6e12, s.bytes / 1e6);
    }
    if (m.first == 0) continue;
    // Each process's own warm-up (a restarted fusion replays its journal and re-summarises) is
    // its first 10 minutes: left out of its slope.
    for (auto& [inst, pts] : by_instance) {
      const double t0 = pts.front().first;
      pts.erase(pts.begin(), std::find_if(pts.begin(), pts.end(), [t0](const auto& p) {
                  return p.first >= t0 + kInstanceWarmupH;
                }));
    }
    const std::vector<std::pair<double, double>>* longest = nullptr;
    double span = -1;
    for (const auto& [inst, pts] : by_instance) {
      if (pts.empty()) continue;
      const double sp = pts.back().first - pts.front().first;
      if (sp > span) span = sp, longest = &pts;
    }
    if (longest && longest->size() >= 3) {
      double st = 0, sm = 0;
      for (const auto& [t, mb] : *longest) st += t, sm += mb;
      const double n = static_cast<double>(longest->size());
      st /= n;
      sm /= n;
      double stt = 0, stm = 0;
      for (const auto& [t, mb] : *longest) stt += (t - st) * (t - st), stm += (t - st) * (mb - sm);
      m.slope_mb_per_h = stt > 0 ? stm / stt : 0;
      m.span_h = span;
      m.samples = static_cast<int>(longest->size());
    }
    out[key] = m;
  }
  return out;
}

std::map<uint32_t, std::vector<std::pair<int64_t, uint64_t>>> Observer::SolveTimes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return solve_us_;
}

std::map<uint32_t, Eigen::Vector3d> Observer::LatestPositions() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<uint32_t, Eigen::Vector3d> out;
  for (const auto& [id, series] : truth_)
    if (!series.empty())
      out[id] = Eigen::Vector3d(series.back().x, series.back().y, series.back().z);
  return out;
}

uint32_t Observer::Instances(uint32_t node, const std::string& service) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = instance_.find({node, service});
  return it == instance_.end() ? 0 : it->second.count;
}

uint64_t Observer::Counter(uint32_t node, const std::string& service,
                           const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = health_.find({node, service});
  if (it == health_.end()) return 0;
  auto c = it->second.find(name);
  return c == it->second.end() ? 0 : c->second;
}

uint64_t Observer::CounterTotal(uint32_t node, const std::string& service,
                                const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = by_pid_.find({node, service});
  if (it == by_pid_.end()) return 0;
  uint64_t total = 0;
  for (const auto& [pid, counters] : it->second) {
    auto c = counters.find(name);
    if (c != counters.end()) total += c->second;
  }
  return total;
}

}  // namespace meshsense::mission
