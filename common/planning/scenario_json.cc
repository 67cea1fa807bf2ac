#include "common/planning/scenario_json.h"

#include <cmath>
#include <stdexcept>

namespace meshsense::planning {

namespace {

using nlohmann::json;

[[noreturn]] void Bad(const std::string& what) { throw std::invalid_argument(what); }

double Number(const json& j, const std::string& key) {
  if (!j.is_number()) Bad("'" + key + "' must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) Bad("'" + key + "' is not finite");
  return v;
}

double NumberOr(const json& obj, const char* key, double fallback, const std::string& where) {
  if (!obj.contains(key)) return fallback;
  return Number(obj.at(key), where + key);
}

std::vector<double> Numbers(const json& j, const std::string& key, int size = -1) {
  if (!j.is_array()) Bad("'" + key + "' must be an array of numbers");
  if (size >= 0 && static_cast<int>(j.size()) != size)
    Bad("'" + key + "' must have " + std::to_string(size) + " numbers");
  std::vector<double> out;
  for (size_t i = 0; i < j.size(); ++i)
    out.push_back(Number(j[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace

void ScenarioFromJson(const json& doc, Scenario* scenario, Plan* plan) {
  if (!doc.is_object()) Bad("the input must be a JSON object");
  Scenario s;
  if (doc.contains("comm")) {
    if (!doc["comm"].is_string() || !ParseComm(doc["comm"].get<std::string>(), &s.comm))
      Bad("'comm' must be \"perfect\", \"direct\" or \"multihop\"");
  }
  if (doc.contains("base")) {
    const auto b = Numbers(doc["base"], "base", 3);
    s.base = Vec3(b[0], b[1], b[2]);
  }
  s.dt_s = NumberOr(doc, "dt", s.dt_s, "");
  if (doc.contains("link")) {
    const json& l = doc["link"];
    if (!l.is_object()) Bad("'link' must be an object");
    const std::string kind = l.value("kind", "erfc");
    if (kind == "erfc") {
      s.link = models::LinkModel::Erfc(NumberOr(l, "center", 461.0, "link."),
                                       NumberOr(l, "width", 195.0, "link."),
                                       NumberOr(l, "offset", 0.085, "link."));
    } else if (kind == "disc") {
      s.link = models::LinkModel::Disc(NumberOr(l, "radius", 0.0, "link."));
    } else if (kind == "perfect") {
      s.link = models::LinkModel::Perfect();
    } else {
      Bad("'link.kind' must be \"erfc\", \"disc\" or \"perfect\"");
    }
  }
  s.rssi_sigma_db = NumberOr(doc, "sigma_db", s.rssi_sigma_db, "");
  if (doc.contains("bearing_sigma_deg"))
    s.bearing_sigma_rad = Number(doc["bearing_sigma_deg"], "bearing_sigma_deg") * M_PI / 180.0;
  if (doc.contains("Q")) {
    const auto q = Numbers(doc["Q"], "Q", 4);
    s.rssi_q_diag = Vec4(q[0], q[1], q[2], q[3]);
  }
  s.measurements_per_step = NumberOr(doc, "measurements_per_step", 1.0, "");

  if (!doc.contains("vehicles") || !doc["vehicles"].is_array()) Bad("'vehicles' must be an array");
  Plan p;
  int steps = -1;
  for (size_t i = 0; i < doc["vehicles"].size(); ++i) {
    const json& v = doc["vehicles"][i];
    const std::string w = "vehicles[" + std::to_string(i) + "].";
    if (!v.is_object()) Bad("'" + w.substr(0, w.size() - 1) + "' must be an object");
    VehicleState st;
    st.x_m = NumberOr(v, "x", 0.0, w);
    st.y_m = NumberOr(v, "y", 0.0, w);
    st.z_m = NumberOr(v, "z", st.z_m, w);
    st.psi_rad = NumberOr(v, "psi", 0.0, w);
    st.v0_mps = NumberOr(v, "v0", st.v0_mps, w);
    st.omega_max_rps = NumberOr(v, "omega_max", st.omega_max_rps, w);
    if (!v.contains("turn_rates")) Bad("'" + w + "turn_rates' is missing");
    std::vector<double> u = Numbers(v["turn_rates"], w + "turn_rates");
    if (u.empty()) Bad("'" + w + "turn_rates' is empty");
    if (steps >= 0 && static_cast<int>(u.size()) != steps)
      Bad("every vehicle needs the same number of turn rates");
    steps = static_cast<int>(u.size());
    for (double x : u)
      if (std::abs(x) > st.omega_max_rps * (1 + 1e-9))
        Bad("'" + w + "turn_rates' exceeds omega_max");
    s.vehicles.push_back(st);
    p.push_back(u);
  }
  if (s.vehicles.empty()) Bad("no vehicles");
  s.steps = steps;

  if (!doc.contains("targets") || !doc["targets"].is_array()) Bad("'targets' must be an array");
  for (size_t j = 0; j < doc["targets"].size(); ++j) {
    const json& t = doc["targets"][j];
    const std::string w = "targets[" + std::to_string(j) + "].";
    if (!t.is_object()) Bad("'" + w.substr(0, w.size() - 1) + "' must be an object");
    TargetPrior tp;
    const std::string sensor = t.value("sensor", "rssi");
    if (sensor == "bearing") {
      tp.sensor = Sensor::kBearing;
    } else if (sensor != "rssi") {
      Bad("'" + w + "sensor' must be \"rssi\" or \"bearing\"");
    }
    if (!t.contains("mean")) Bad("'" + w + "mean' is missing");
    if (!t.contains("cov")) Bad("'" + w + "cov' is missing");
    const auto m = Numbers(t["mean"], w + "mean", 4);
    const auto c = Numbers(t["cov"], w + "cov", 16);
    tp.mean = Vec4(m[0], m[1], m[2], m[3]);
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) tp.cov(r, k) = c[r * 4 + k];
    s.targets.push_back(tp);
  }
  const std::string err = Validate(s);
  if (!err.empty()) Bad(err);
  *scenario = s;
  *plan = p;
}

json UtilityToJson(const Scenario& s, const UtilityDetails& d) {
  json out;
  out["utility"] = d.utility;
  out["per_target"] = d.per_target;
  out["beta"] = d.beta;
  out["hops"] = d.hops;
  out["steps"] = s.steps;
  out["comm"] = CommName(s.comm);
  return out;
}

json EvalUtilityJson(const json& doc) {
  Scenario s;
  Plan p;
  ScenarioFromJson(doc, &s, &p);
  UtilityDetails d;
  std::string err;
  EvaluatePlan(s, p, &d, &err);
  if (!err.empty()) Bad(err);
  return UtilityToJson(s, d);
}

}  // namespace meshsense::planning
