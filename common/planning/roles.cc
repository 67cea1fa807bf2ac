#include "common/planning/roles.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace meshsense::planning {

namespace {

// The point a target's sensors head for, and the unit vector from the target to the base.
Eigen::Vector2d SensingPoint(const Vec3& base, const TargetPrior& t, double standoff_m,
                             Eigen::Vector2d* towards_base) {
  const Eigen::Vector2d mu = t.mean.head<2>();
  const Eigen::Vector2d d = base.head<2>() - mu;
  const double n = d.norm();
  *towards_base = n > 1e-9 ? Eigen::Vector2d(d / n) : Eigen::Vector2d(1, 0);
  if (n <= standoff_m) return mu;
  return mu + standoff_m * *towards_base;
}

// Value of s sensors over a chain of r relays at a target worth w whose sensing point is
// distance_m from the base.
double ShareValue(double w, int s, int r, double distance_m, const models::LinkModel& link,
                  double z_m, double base_z_m, const RoleOptions& o) {
  if (s <= 0) return 0.0;
  const double g = std::clamp(o.extra_sensor_gain, 0.0, 0.999);
  const double sensors = (1.0 - std::pow(g, s)) / (1.0 - g);
  return w * sensors * (ChainDelivery(link, distance_m, r, z_m, base_z_m) + o.late_value);
}

}  // namespace

std::vector<int> MinCostAssignment(const std::vector<std::vector<double>>& cost) {
  // The Hungarian algorithm (Kuhn-Munkres with potentials), O(n^2 m), rows <= columns.
  const int n = static_cast<int>(cost.size());
  if (n == 0) return {};
  const int m = static_cast<int>(cost[0].size());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(m + 1, inf);
    std::vector<bool> used(m + 1, false);
    do {
      used[j0] = true;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> row_to_col(n, -1);
  for (int j = 1; j <= m; ++j)
    if (p[j] > 0) row_to_col[p[j] - 1] = j - 1;
  return row_to_col;
}

double RoleOptions::PullFor(Role r) const {
  return r == Role::kRelay ? relay_pull_nats_per_km : sensor_pull_nats_per_km;
}

double TargetValue(const TargetPrior& t, const RoleOptions& o) {
  const double var = std::max(0.0, 0.5 * (t.cov(0, 0) + t.cov(1, 1)));
  const double ref = std::max(1e-3, o.sigma_ref_m);
  const double w = std::log1p(var / (ref * ref));
  return std::isfinite(w) ? w : 0.0;
}

double ChainDelivery(const models::LinkModel& link, double distance_m, int relays, double z_m,
                     double base_z_m) {
  const int hops = std::max(0, relays) + 1;
  const double h = std::max(0.0, distance_m) / hops;
  // Relays fly at the aircraft's altitude; only the last hop comes down to the base antenna.
  const double air = link.Beta(h);
  const double last = link.Beta(std::hypot(h, z_m - base_z_m));
  return std::pow(air, hops - 1) * last;
}

Formation AssignRoles(const Vec3& base, const models::LinkModel& link,
                      const std::vector<Vec3>& vehicles, const std::vector<TargetPrior>& targets,
                      const RoleOptions& o, const Formation* previous) {
  Formation f;
  const int n = static_cast<int>(vehicles.size());
  const int m = static_cast<int>(targets.size());
  if (n == 0 || m == 0) return f;
  double z = 0;
  for (const Vec3& v : vehicles) z += v[2];
  z /= n;

  std::vector<double> w(m), dist(m);
  std::vector<Eigen::Vector2d> sense(m), towards(m);
  for (int g = 0; g < m; ++g) {
    w[g] = TargetValue(targets[g], o);
    sense[g] = SensingPoint(base, targets[g], o.standoff_m, &towards[g]);
    dist[g] = (sense[g] - base.head<2>()).norm();
  }
  // best[g][k]: the best split of k aircraft at target g into sensors and relays.
  std::vector<std::vector<double>> best(m, std::vector<double>(n + 1, 0.0));
  std::vector<std::vector<int>> best_s(m, std::vector<int>(n + 1, 0));
  for (int g = 0; g < m; ++g)
    for (int k = 1; k <= n; ++k)
      for (int s = 1; s <= k; ++s) {
        const double v = ShareValue(w[g], s, k - s, dist[g], link, z, base[2], o);
        if (v > best[g][k] + 1e-12) {
          best[g][k] = v;
          best_s[g][k] = s;
        }
      }
  // dp[g][k]: the best value of targets 0..g-1 with k aircraft; every aircraft is used.
  std::vector<std::vector<double>> dp(m + 1, std::vector<double>(n + 1, -1.0));
  std::vector<std::vector<int>> take(m + 1, std::vector<int>(n + 1, 0));
  dp[0][0] = 0.0;
  for (int g = 0; g < m; ++g)
    for (int k = 0; k <= n; ++k) {
      if (dp[g][k] < 0) continue;
      for (int a = 0; k + a <= n; ++a) {
        const double v = dp[g][k] + best[g][a];
        if (v > dp[g + 1][k + a] + 1e-12) {
          dp[g + 1][k + a] = v;
          take[g + 1][k + a] = a;
        }
      }
    }
  f.sensors.assign(m, 0);
  f.relays.assign(m, 0);
  for (int g = m, k = n; g > 0; --g) {
    const int a = take[g][k];
    f.sensors[g - 1] = a > 0 ? best_s[g - 1][a] : 0;
    f.relays[g - 1] = a - f.sensors[g - 1];
    k -= a;
  }
  f.value = dp[m][n];
  // Hysteresis: keep the previous allocation unless the best is clearly better.
  if (previous && static_cast<int>(previous->sensors.size()) == m &&
      static_cast<int>(previous->relays.size()) == m) {
    double v = 0;
    int used = 0;
    for (int g = 0; g < m; ++g) {
      v +=
          ShareValue(w[g], previous->sensors[g], previous->relays[g], dist[g], link, z, base[2], o);
      used += previous->sensors[g] + previous->relays[g];
    }
    if (used == n && v * (1.0 + o.keep_margin) >= f.value) {
      f.sensors = previous->sensors;
      f.relays = previous->relays;
      f.value = v;
    }
  }
  f.delivery.resize(m);
  for (int g = 0; g < m; ++g) f.delivery[g] = ChainDelivery(link, dist[g], f.relays[g], z, base[2]);

  // Slots: sensors spread around the sensing side of the target, relays evenly on the line from
  // the base to the sensing point (1 nearest the base).
  std::vector<RoleSlot> slots;
  for (int g = 0; g < m; ++g) {
    const Eigen::Vector2d mu = targets[g].mean.head<2>();
    const double r = (sense[g] - mu).norm();
    for (int i = 0; i < f.sensors[g]; ++i) {
      // The first sensor heads for the target itself: orbiting it gives the range measurements
      // the geometry that a point off to one side lacks (the ring ambiguity). Further sensors
      // spread around the sensing side.
      if (i == 0) {
        slots.push_back({g, Role::kSensor, 0, mu});
        continue;
      }
      const double a = (i % 2 ? 1.0 : -1.0) * ((i + 1) / 2) * M_PI / 3.0;
      const Eigen::Vector2d u(std::cos(a) * towards[g][0] - std::sin(a) * towards[g][1],
                              std::sin(a) * towards[g][0] + std::cos(a) * towards[g][1]);
      slots.push_back({g, Role::kSensor, 0, mu + r * u});
    }
    for (int j = 1; j <= f.relays[g]; ++j) {
      const double frac = static_cast<double>(j) / (f.relays[g] + 1);
      slots.push_back({g, Role::kRelay, j, base.head<2>() + frac * (sense[g] - base.head<2>())});
    }
  }
  // Each aircraft takes a slot so that the total distance flown to the slots is least.
  std::vector<std::vector<double>> cost(n, std::vector<double>(slots.size()));
  for (int i = 0; i < n; ++i)
    for (size_t j = 0; j < slots.size(); ++j)
      cost[i][j] = (vehicles[i].head<2>() - slots[j].goal).norm();
  // Hysteresis: the slot an aircraft held (same target, role and place in the chain) is nearer.
  if (previous && static_cast<int>(previous->vehicle.size()) == n)
    for (int i = 0; i < n; ++i)
      for (size_t j = 0; j < slots.size(); ++j) {
        const RoleSlot& was = previous->vehicle[i];
        if (was.target == slots[j].target && was.role == slots[j].role &&
            was.relay_index == slots[j].relay_index)
          cost[i][j] -= o.keep_slot_m;
      }
  const std::vector<int> slot_of = MinCostAssignment(cost);
  f.vehicle.assign(n, RoleSlot{});
  for (int i = 0; i < n; ++i) f.vehicle[i] = slots[slot_of[i]];
  return f;
}

}  // namespace meshsense::planning
