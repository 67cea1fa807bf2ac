#include "common/planning/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <Eigen/Cholesky>

#include "common/estimation/gaussian_sum.h"
#include "common/estimation/random.h"
#include "common/estimation/simulate.h"
#include "common/estimation/ukf.h"
#include "common/models/unicycle.h"
#include "common/planning/rng.h"
#include "common/planning/utility.h"

namespace meshsense::planning {

namespace {

double LogDet(const Mat4& p) {
  Eigen::LLT<Mat4> llt(0.5 * (p + p.transpose()));
  if (llt.info() != Eigen::Success) return std::nan("");
  return 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
}

double PositionError(const Vec4& est, const Vec4& truth) {
  return std::hypot(est[0] - truth[0], est[1] - truth[1]);
}

}  // namespace

double ClosedLoopResult::RmsUntil(double t_max) const {
  if (error_m.empty()) return std::nan("");
  double acc = 0;
  for (const auto& e : error_m) {
    double s = 0;
    int n = 0;
    for (size_t i = 0; i < t_s.size() && t_s[i] <= t_max + 1e-9; ++i, ++n) s += e[i] * e[i];
    acc += n ? std::sqrt(s / n) : 0.0;
  }
  return acc / error_m.size();
}

double ClosedLoopResult::ErrorAt(double t_max) const {
  if (error_m.empty() || t_s.empty()) return std::nan("");
  size_t i = 0;
  while (i + 1 < t_s.size() && t_s[i + 1] <= t_max + 1e-9) ++i;
  double acc = 0;
  for (const auto& e : error_m) acc += e[i];
  return acc / error_m.size();
}

ClosedLoopResult RunClosedLoop(const ClosedLoopConfig& c) {
  ClosedLoopResult out;
  const int nv = static_cast<int>(c.planning.vehicles.size());
  const int ne = static_cast<int>(c.emitters.size());
  if (nv == 0 || ne == 0 || static_cast<int>(c.initial_means.size()) != ne) return out;
  const double dt = c.planning.dt_s;
  const int ticks = std::max(1, static_cast<int>(std::lround(dt * c.beacon_rate_hz)));
  const double dt_tick = dt / ticks;
  const int total_steps = static_cast<int>(std::lround(c.duration_s / dt));
  const int execute = std::max(1, c.execute_steps);

  estimation::RssiTuning tuning = c.tuning;
  tuning.p0 = c.initial_cov;
  std::vector<std::unique_ptr<estimation::RssiEstimator>> fused, all;
  std::vector<double> last_fused(ne, 0.0), last_all(ne, 0.0);
  auto make = [&](const Vec4& mean) -> std::unique_ptr<estimation::RssiEstimator> {
    if (c.gaussian_sum) {
      auto f = std::make_unique<estimation::RssiGaussianSumUkf>(tuning, c.ukf);
      if (f->InitializeGaussian(mean, c.initial_cov) != estimation::Status::kOk) return nullptr;
      return f;
    }
    auto f = std::make_unique<estimation::RssiUkf>(tuning, c.ukf);
    if (f->Reset(mean, c.initial_cov) != estimation::Status::kOk) return nullptr;
    return f;
  };
  for (int j = 0; j < ne; ++j) {
    fused.push_back(make(c.initial_means[j]));
    all.push_back(make(c.initial_means[j]));
    if (!fused.back() || !all.back()) return out;
  }
  const double logdet0 = LogDet(c.initial_cov);
  estimation::Rng rng(c.seed);

  std::vector<models::Pose2> pose(nv);
  for (int n = 0; n < nv; ++n) {
    const auto& v = c.planning.vehicles[n];
    pose[n] = {v.x_m, v.y_m, v.psi_rad};
  }
  auto scripted = [&](int n) {
    return n < static_cast<int>(c.scripted.size()) && static_cast<bool>(c.scripted[n]);
  };
  bool any_planned = false;
  for (int n = 0; n < nv; ++n) any_planned |= !scripted(n);

  Scenario net;  // the simulated network
  net.comm = c.network;
  net.link = c.network_link;
  net.base = c.planning.base;

  out.error_m.assign(ne, {});
  out.sigma_m.assign(ne, {});
  out.path.assign(nv, {});
  out.beta.assign(nv, {});
  out.hops.assign(nv, {});
  out.produced_by_vehicle.assign(nv, 0);
  out.delivered_by_vehicle.assign(nv, 0);
  std::vector<Vec3> pos(nv);
  std::vector<double> beta(nv);
  std::vector<int> hops(nv);
  auto positions = [&] {
    for (int n = 0; n < nv; ++n)
      pos[n] = Vec3(pose[n].x_m, pose[n].y_m, c.planning.vehicles[n].z_m);
  };
  auto record = [&](double t) {
    out.t_s.push_back(t);
    positions();
    DeliveryProbabilities(net, pos.data(), nv, beta.data(), hops.data());
    for (int j = 0; j < ne; ++j) {
      out.error_m[j].push_back(PositionError(fused[j]->mean(), c.emitters[j]));
      const Mat4 p = fused[j]->covariance();
      out.sigma_m[j].push_back(std::sqrt(std::max(0.0, p(0, 0) + p(1, 1))));
    }
    for (int n = 0; n < nv; ++n) {
      out.path[n].push_back(pos[n]);
      out.beta[n].push_back(beta[n]);
      out.hops[n].push_back(hops[n]);
    }
  };
  record(0.0);

  std::vector<double> shadow(nv * ne, 0.0);
  if (c.shadow_sigma_db > 0)
    for (double& x : shadow) x = c.shadow_sigma_db * rng.Normal();
  Plan plan(nv, std::vector<double>(c.planning.steps, 0.0)), previous;
  Formation formation;  // the last epoch's (c.roles)
  int plan_start = 0;
  const Vec4 q_step = tuning.q.diagonal() * (dt / tuning.step_s);
  for (int k = 0; k < total_steps; ++k) {
    if (any_planned && k % execute == 0) {
      Scenario sc = c.planning;
      sc.rssi_q_diag = q_step;
      for (int n = 0; n < nv; ++n) {
        sc.vehicles[n].x_m = pose[n].x_m;
        sc.vehicles[n].y_m = pose[n].y_m;
        sc.vehicles[n].psi_rad = models::WrapAngle(pose[n].psi_rad);
      }
      sc.targets.clear();
      for (int j = 0; j < ne; ++j) {
        TargetPrior tp;
        tp.sensor = Sensor::kRssi;
        tp.mean = fused[j]->mean();
        const Mat4 p = fused[j]->covariance();
        tp.cov = 0.5 * (p + p.transpose());
        sc.targets.push_back(tp);
      }
      PlannerOptions po = c.planner;
      if (c.roles && !sc.targets.empty()) {
        std::vector<Vec3> at;
        for (const auto& v : sc.vehicles) at.emplace_back(v.x_m, v.y_m, v.z_m);
        formation = AssignRoles(sc.base, sc.link, at, sc.targets, c.role_options,
                                formation.Empty() ? nullptr : &formation);
        for (const auto& slot : formation.vehicle) {
          sc.goals.push_back(slot.goal);
          sc.goal_pull.push_back(c.role_options.PullFor(slot.role));
        }
      }
      if (Validate(sc).empty()) {
        po.ga.seed = Rng::Derive(c.seed, 7, static_cast<uint64_t>(k));
        PlanResult r = PlanEpoch(sc, po, previous.empty() ? nullptr : &previous, execute);
        plan = r.plan;
        previous = plan;
        plan_start = k;
        out.planner_evaluations += r.evaluations;
        ++out.epochs;
        if (c.on_epoch) c.on_epoch(k * dt, sc, r);
      }
    }
    const int idx = std::min(k - plan_start, c.planning.steps - 1);
    for (int tick = 0; tick < ticks; ++tick) {
      const double t = (k * ticks + tick + 1) * dt_tick;
      for (int n = 0; n < nv; ++n) {
        const auto& v = c.planning.vehicles[n];
        double u = scripted(n) ? c.scripted[n](t - dt_tick, pose[n]) : plan[n][idx];
        u = std::clamp(u, -v.omega_max_rps, v.omega_max_rps);
        pose[n] = models::UnicycleStep(pose[n], u, v.v0_mps, dt_tick);
        if (c.shadow_sigma_db > 0) {
          const double rho = std::exp(-v.v0_mps * dt_tick / c.shadow_distance_m);
          for (int j = 0; j < ne; ++j) {
            double& x = shadow[n * ne + j];
            x = rho * x + std::sqrt(1 - rho * rho) * c.shadow_sigma_db * rng.Normal();
          }
        }
      }
      positions();
      DeliveryProbabilities(net, pos.data(), nv, beta.data(), hops.data());
      for (int n = 0; n < nv; ++n) {
        bool drawn = false, delivered = false;
        for (int j = 0; j < ne; ++j) {
          const Vec4& e = c.emitters[j];
          const double dx = pos[n][0] - e[0], dy = pos[n][1] - e[1], dz = pos[n][2];
          if (dx * dx + dy * dy + dz * dz > c.listen_radius_m * c.listen_radius_m) continue;
          if (!drawn) {  // one packet per vehicle per beacon period carries all its readings
            delivered = rng.Uniform() < beta[n];
            drawn = true;
          }
          const double z =
              estimation::SimulateRssi(e, pos[n], c.sigma_db, false, rng) + shadow[n * ne + j];
          ++out.produced;
          ++out.produced_by_vehicle[n];
          all[j]->Predict(t - last_all[j]);
          last_all[j] = t;
          if (all[j]->Update(z, pos[n]) != estimation::Status::kOk) ++out.filter_errors;
          if (delivered) {
            ++out.delivered;
            ++out.delivered_by_vehicle[n];
            fused[j]->Predict(t - last_fused[j]);
            last_fused[j] = t;
            if (fused[j]->Update(z, pos[n]) != estimation::Status::kOk) ++out.filter_errors;
          }
        }
      }
    }
    record((k + 1) * dt);
  }
  const double t_end = total_steps * dt;
  for (int j = 0; j < ne; ++j) {
    fused[j]->Predict(t_end - last_fused[j]);
    all[j]->Predict(t_end - last_all[j]);
    out.final_error_m.push_back(out.error_m[j].back());
    double s = 0;
    for (double e : out.error_m[j]) s += e * e;
    out.rms_error_m.push_back(std::sqrt(s / out.error_m[j].size()));
    out.delivered_mi += 0.5 * (logdet0 - LogDet(fused[j]->covariance()));
    out.all_mi += 0.5 * (logdet0 - LogDet(all[j]->covariance()));
  }
  return out;
}

}  // namespace meshsense::planning
