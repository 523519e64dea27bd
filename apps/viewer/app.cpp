// The viewer's composition: the state dump and the keyboard shortcuts (see app.hpp).

#include "app.hpp"

#include <cmath>
#include <vector>

namespace softmanip::viewer {

namespace {

nlohmann::ordered_json vec2(const Vector2d& p) { return nlohmann::ordered_json::array({p.x(), p.y()}); }

nlohmann::ordered_json vector_json(const Eigen::VectorXd& v) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i)
    a.push_back(std::isfinite(v[i]) ? nlohmann::ordered_json(v[i]) : nullptr);
  return a;
}

} // namespace

nlohmann::ordered_json state_json(const Session& s, const View& v) {
  using json = nlohmann::ordered_json;
  const int H = s.model().num_handles();
  const ControlLayout& layout = s.model().controls;
  json j;
  j["scene"] = s.scene_name();
  j["mode"] = to_string(s.mode());
  j["dynamics"] = s.dynamics();
  j["gravity"] = s.parameters().gravity;
  j["paused"] = s.paused();
  j["frames"] = s.frame_count();
  const Geometry& geometry_ = v.geometry();
  j["content_scale"] = vec2(geometry_.content_scale);
  j["window_size"] = vec2(geometry_.window_size);
  j["framebuffer_size"] = vec2(geometry_.framebuffer_size);
  j["view"] = {{"framebuffer_pixels_per_unit", v.transform().scale},
               {"window_pixels_per_unit", v.window_pixels_per_unit()},
               {"origin_framebuffer", vec2(v.transform().origin)},
               {"scene_rect_window", json::array({vec2(v.scene_rect_window().lo), vec2(v.scene_rect_window().hi)})}};
  j["control"] = vector_json(s.control());
  j["solved_control"] = vector_json(s.solved_control());
  json angles = json::array(), handles = json::array();
  for (int h = 0; h < H; ++h) {
    angles.push_back(s.handle_angle(h));
    json nodes = json::array();
    for (const Pin& p : s.model().pins)
      if (p.handle == h) nodes.push_back(p.node);
    handles.push_back({{"fixed", !s.handle_movable(h)},
                       {"translation", vec2(s.handle_translation(h))},
                       {"angle", s.handle_angle(h)},
                       {"center", vec2(s.handle_center(h))},
                       {"tip", vec2(s.handle_tip(h))},
                       {"center_window", vec2(v.world_to_window(s.handle_center(h)))},
                       {"tip_window", vec2(v.world_to_window(s.handle_tip(h)))},
                       {"nodes", nodes}});
  }
  j["handle_angles"] = angles;
  j["handles"] = handles;
  // The actuators' controls through the layout, one list per kind under its scene key ("cables":
  // [{"tension": …}], "cavities": [{"pressure": …}], …); the first control under the kind's word,
  // every one in "controls".
  for (const ActuatorKind* kind : actuator_kinds()) j[kind->json_key] = json::array();
  for (int a = 0; a < s.num_actuators(); ++a) {
    const Actuator& act = *s.model().actuators[a];
    const ActuatorKind& kind = act.kind_info();
    json points = json::array();
    for (const Vector2d& p : act.polyline(s.x()))
      points.push_back(vec2(p));
    json entry, controls = json::array();
    for (int c = 0; c < s.num_actuator_controls(a); ++c) {
      const ControlSpec& spec = s.actuator_spec(a, c);
      const int k = layout.actuators[a][c];
      const Range slider = s.actuator_slider_range(a, c);
      json control;
      control["value"] = s.actuator_value(a, c);
      control["name"] = spec.name;
      control["control_index"] = k;
      control["range"] = vector_json(Eigen::Vector2d(spec.range.lower, spec.range.upper));
      control["slider_range"] = vector_json(Eigen::Vector2d(slider.lower, slider.upper));
      control["solved"] = std::isfinite(s.solved_control()[k]) ? json(s.solved_control()[k]) : json(nullptr);
      if (c == 0) { // the first control also at the top of the entry, named by its kind's word
        entry[kind.control_word] = control["value"];
        for (const char* key : {"name", "control_index", "range", "slider_range", "solved"}) entry[key] = control[key];
      }
      controls.push_back(std::move(control));
    }
    entry["controls"] = std::move(controls);
    entry["points"] = points;
    j[kind.json_key].push_back(std::move(entry));
  }
  j["arrow_length"] = s.arrow_length();
  json positions = json::array(), rest = json::array();
  for (int i = 0; i < s.model().num_nodes; ++i) {
    positions.push_back(vec2(node(s.x(), i)));
    rest.push_back(vec2(node(s.model().rest, i)));
  }
  j["positions"] = positions;
  j["rest_positions"] = rest;
  json targets = json::array(), targets_w = json::array(), features = json::array(), features_w = json::array(),
       errors = json::array();
  const std::vector<Vector2d> fp = s.feature_positions();
  for (size_t f = 0; f < s.targets().size(); ++f) {
    targets.push_back(vec2(s.targets()[f]));
    targets_w.push_back(vec2(v.world_to_window(s.targets()[f])));
  }
  for (size_t f = 0; f < fp.size(); ++f) {
    features.push_back(vec2(fp[f]));
    features_w.push_back(vec2(v.world_to_window(fp[f])));
    errors.push_back(f < s.targets().size() ? (fp[f] - s.targets()[f]).norm() : 0.0);
  }
  j["targets"] = targets;
  j["targets_window"] = targets_w;
  j["features"] = features;
  j["features_window"] = features_w;
  j["feature_errors"] = errors;
  j["objective"] = s.objective();
  j["solve"] = {{"ok", s.status().ok},
                {"partial", s.status().partial},
                {"message", s.status().message},
                {"failure", s.status().failure},
                {"iterations", s.status().iterations},
                {"gradient_norm", s.status().gradient_norm},
                {"failures", s.status().failures}};
  j["ik"] = {{"method", to_string(s.ik_settings().method)},
             {"gradient", to_string(s.ik_settings().gradient)},
             {"running", s.ik_status().running},
             {"done", s.ik_status().done},
             {"iterations", s.ik_status().iterations},
             {"restarts", s.ik_status().restarts},
             {"cold_starts", s.ik_status().cold_starts},
             {"snaps", s.ik_status().snaps},
             {"message", s.ik_status().message},
             {"error", s.ik_status().error}};
  return j;
}

const ShortcutHelp kShortcuts[8] = {
    {"Space", "toggle simulate / manipulate"},
    {"d", "dynamics (implicit Euler) on/off"},
    {"g", "gravity on/off"},
    {"s", "slow motion on/off (dynamics)"},
    {"r", "reset positions, controls, targets"},
    {"p", "run / pause"},
    {"n", "single step (while paused)"},
    {"f", "fit the view"},
};

bool apply_shortcut(App& app, char key) {
  switch (key) {
  case ' ': app.session.toggle_mode(); return true;
  case 'd': app.session.set_dynamics(!app.session.dynamics()); return true;
  case 'g': app.session.set_gravity(!app.session.parameters().gravity); return true;
  case 's': app.session.set_slow_motion(!app.session.slow_motion()); return true;
  case 'r': app.session.reset(); return true;
  case 'p': app.session.set_paused(!app.session.paused()); return true;
  case 'n': app.session.single_step(); return true;
  case 'f': app.view.fit_view(); return true;
  default: return false;
  }
}


} // namespace softmanip::viewer
