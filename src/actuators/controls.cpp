// The control layout: every actuator's controls, ordered by group (translations, angles,
// tensions, pressures), then by actuator, then in the actuator's own order.

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/actuators/controls.hpp"
#include "softmanip/core/validate.hpp"

#include "core/json_tree.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace softmanip {

std::string ControlLayout::names_text() const {
  std::string names;
  for (const ControlSpec& spec : specs) names += (names.empty() ? "" : ", ") + spec.name;
  return "u = [" + names + "]";
}

bool ControlLayout::bounded() const {
  for (int k = 0; k < size(); ++k)
    if (std::isfinite(lower[k]) || std::isfinite(upper[k])) return true;
  return false;
}

Eigen::VectorXd ControlLayout::project(const Eigen::VectorXd& u) const {
  return u.cwiseMax(lower).cwiseMin(upper);
}

std::vector<int> ControlLayout::at_bound(const Eigen::VectorXd& u, double tol) const {
  std::vector<int> side(size(), 0);
  for (int k = 0; k < size(); ++k) {
    if (u[k] <= lower[k] + tol) side[k] = -1;
    else if (u[k] >= upper[k] - tol) side[k] = 1;
  }
  return side;
}

ControlLayout make_control_layout(const Scene& scene) {
  // Collect (group, owner, local index, spec), owner −1 − h for handle h, a ≥ 0 for actuator a;
  // actuators' controls are ordered by their kind's place in the table (cables, cavities, …).
  struct Entry {
    ControlSpec spec;
    int owner;
    int local;
    int order;
  };
  std::vector<Entry> entries;
  for (int h = 0; h < scene.num_handles(); ++h) {
    const Handle& handle = scene.handles[h];
    if (handle.fixed) continue;
    const std::string name = "handle " + std::to_string(h);
    entries.push_back({{ControlGroup::translation, name + " x", "length", handle.x_range}, -1 - h, 0, 0});
    entries.push_back({{ControlGroup::translation, name + " y", "length", handle.y_range}, -1 - h, 1, 0});
    entries.push_back({{ControlGroup::angle, name + " angle", "rad", handle.angle_range}, -1 - h, 2, 1});
  }
  const size_t num_actuators = scene.actuators.size();
  std::vector<int> per_kind(actuator_kinds().size() + 1, 0);
  ControlLayout L;
  L.actuators.resize(num_actuators);
  for (size_t a = 0; a < num_actuators; ++a) {
    const ActuatorSpec& actuator = scene.actuators[a];
    if (!actuator.kind()) continue; // validate_scene refuses it
    const int kind = actuator_kind_index(*actuator.kind());
    const std::vector<ControlSpec> specs = actuator.kind()->controls(actuator, per_kind[static_cast<size_t>(kind)]++);
    L.actuators[a].assign(specs.size(), -1);
    for (size_t k = 0; k < specs.size(); ++k)
      entries.push_back({specs[k], static_cast<int>(a), static_cast<int>(k), 2 + kind});
  }
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.order < b.order; });

  L.handles.assign(scene.handles.size(), {});
  const int n = static_cast<int>(entries.size());
  L.lower.resize(n);
  L.upper.resize(n);
  for (int k = 0; k < n; ++k) {
    const Entry& e = entries[k];
    if (e.owner < 0) {
      auto& slots = L.handles[-1 - e.owner];
      if (e.local == 0) slots.translation = k;
      if (e.local == 2) slots.angle = k;
    } else {
      L.actuators[e.owner][e.local] = k;
    }
    L.lower[k] = e.spec.range.lower;
    L.upper[k] = e.spec.range.upper;
    L.specs.push_back(e.spec);
  }
  return L;
}

std::string control_name(const ControlLayout& layout, int k) {
  return k >= 0 && k < layout.size() ? layout.specs[k].name : "control " + std::to_string(k);
}

namespace {

std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

} // namespace

std::vector<ControlKeyframe> parse_control_keyframes(const std::string& json_text, const ControlLayout& layout,
                                                     const std::string& source) {
  using nlohmann::json;
  const auto at = [&](const std::string& pointer) { return source + "#" + pointer; };
  const std::string shape = "an array of keyframes [{\"time\": t, \"control\": [...]}, ...]";
  detail::JsonTree<json> tree; // freed without allocating, also when memory runs out (json_tree.hpp)
  detail::JsonSyntaxError error;
  if (!detail::parse_json_tree(json_text, tree, error)) {
    if (!error.duplicate.empty()) throw InputError(at(error.path), "duplicate key '" + error.duplicate + "'");
    throw InputError(source, "malformed JSON (byte " + std::to_string(error.byte) + "): " + error.message);
  }
  const json& doc = tree.value;
  if (!doc.is_array()) throw InputError(source, "expected " + shape + ", got " + doc.type_name());
  if (doc.empty()) throw InputError(source, "expected at least one keyframe in " + shape);
  std::vector<ControlKeyframe> keyframes;
  for (size_t k = 0; k < doc.size(); ++k) {
    // Appended, not "/" + std::to_string(k): GCC 12 flags that insert with a false -Wrestrict.
    std::string here = "/";
    here += std::to_string(k);
    const json& entry = doc[k];
    if (!entry.is_object())
      throw InputError(at(here), "expected a keyframe {\"time\": t, \"control\": [...]}, got " +
                                     std::string(entry.type_name()));
    for (const auto& [key, value] : entry.items())
      if (key != "time" && key != "control") {
        const std::string best = closest_name(key, {"time", "control"});
        throw InputError(at(here + "/" + detail::json_excerpt(key)), "unknown key '" + detail::json_excerpt(key) + "'" +
                                                   (best.empty() ? "; expected time and control"
                                                                 : "; did you mean '" + best + "'?"));
      }
    for (const char* key : {"time", "control"})
      if (!entry.contains(key)) throw InputError(at(here), std::string("missing key \"") + key + "\"");
    ControlKeyframe f;
    const json& time = entry.at("time");
    if (!time.is_number()) throw InputError(at(here + "/time"), "expected a number, got " + std::string(time.type_name()));
    f.time = time.get<double>();
    check_keyframe_time(at(here + "/time"), f.time, static_cast<int>(k),
                        keyframes.empty() ? nullptr : &keyframes.back().time);
    const json& control = entry.at("control");
    const std::string where = here + "/control";
    if (!control.is_array())
      throw InputError(at(where), "expected an array of " + std::to_string(layout.size()) + " numbers, got " +
                                      std::string(control.type_name()));
    if (static_cast<int>(control.size()) != layout.size())
      throw InputError(at(where), "expected " + std::to_string(layout.size()) + " values (" + layout.names_text() + "), got " +
                                      std::to_string(control.size()));
    f.control.resize(layout.size());
    for (int i = 0; i < layout.size(); ++i) {
      const json& v = control[static_cast<size_t>(i)];
      const std::string entry_path = where + "/" + std::to_string(i);
      if (!v.is_number()) throw InputError(at(entry_path), "expected a number, got " + std::string(v.type_name()));
      const double d = v.get<double>();
      if (!std::isfinite(d)) throw InputError(at(entry_path), "not finite");
      if (d < layout.lower[i] || d > layout.upper[i])
        throw InputError(at(entry_path), layout.specs[static_cast<size_t>(i)].name + " = " + number_text(d) +
                                             " lies outside its range [" + number_text(layout.lower[i]) + ", " +
                                             number_text(layout.upper[i]) + "]");
      f.control[i] = d;
    }
    keyframes.push_back(std::move(f));
  }
  return keyframes;
}

Eigen::VectorXd interpolate_keyframes(const std::vector<ControlKeyframe>& keyframes, double t) {
  if (t <= keyframes.front().time) return keyframes.front().control;
  if (t >= keyframes.back().time) return keyframes.back().control;
  const auto next = std::upper_bound(keyframes.begin(), keyframes.end(), t,
                                     [](double time, const ControlKeyframe& f) { return time < f.time; });
  const ControlKeyframe& b = *next;
  const ControlKeyframe& a = *(next - 1);
  const double w = (t - a.time) / (b.time - a.time);
  return (1.0 - w) * a.control + w * b.control;
}

} // namespace softmanip
