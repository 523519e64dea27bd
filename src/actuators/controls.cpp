// The control layout: every actuator's controls, ordered by group (translations, angles,
// tensions, pressures), then by actuator, then in the actuator's own order.

#include "softmanip/actuator.hpp"
#include "softmanip/controls.hpp"

#include <algorithm>
#include <cmath>

namespace softmanip {

int Scene::num_controls() const {
  int n = 0;
  for (const Handle& h : handles) n += h.fixed ? 0 : 3;
  return n + static_cast<int>(cables.size() + cavities.size());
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
  // Collect (group, owner, local index, spec), owner −1 − h for handle h, a ≥ 0 for actuator a.
  struct Entry {
    ControlSpec spec;
    int owner;
    int local;
  };
  std::vector<Entry> entries;
  for (int h = 0; h < scene.num_handles(); ++h) {
    const Handle& handle = scene.handles[h];
    if (handle.fixed) continue;
    const std::string name = "handle " + std::to_string(h);
    entries.push_back({{ControlGroup::translation, name + " x", "length", handle.x_range}, -1 - h, 0});
    entries.push_back({{ControlGroup::translation, name + " y", "length", handle.y_range}, -1 - h, 1});
    entries.push_back({{ControlGroup::angle, name + " angle", "rad", handle.angle_range}, -1 - h, 2});
  }
  const auto actuators = make_actuators(scene);
  for (size_t a = 0; a < actuators.size(); ++a) {
    const std::vector<ControlSpec> specs = actuators[a]->controls();
    for (size_t k = 0; k < specs.size(); ++k) entries.push_back({specs[k], static_cast<int>(a), static_cast<int>(k)});
  }
  std::stable_sort(entries.begin(), entries.end(),
                   [](const Entry& a, const Entry& b) { return a.spec.group < b.spec.group; });

  ControlLayout L;
  L.handles.assign(scene.handles.size(), {});
  L.actuators.resize(actuators.size());
  for (size_t a = 0; a < actuators.size(); ++a) L.actuators[a].assign(actuators[a]->controls().size(), -1);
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

} // namespace softmanip
