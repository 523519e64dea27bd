// The JSON outputs of the table (softmanip/io/writers.hpp): a statics result, a time series and
// the IK result record, the one place an IK run is serialised (the CLI's `ik -o result.json`,
// Python's IkResult.write and the viewer's save all write this record).

#include "softmanip/io/writers.hpp"

#include "softmanip/energy/fields.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace softmanip::io {

using nlohmann::ordered_json;

namespace {

ordered_json points_to_json(const std::vector<Eigen::Vector2d>& points) {
  ordered_json a = ordered_json::array();
  for (const Eigen::Vector2d& p : points) a.push_back(ordered_json::array({p.x(), p.y()}));
  return a;
}

ordered_json active_bounds_json(const std::vector<ActiveBound>& bounds, const Model& model) {
  ordered_json a = ordered_json::array();
  for (const ActiveBound& b : bounds)
    a.push_back({{"control", b.control},
                 {"name", model.controls.specs[static_cast<std::size_t>(b.control)].name},
                 {"bound", b.side < 0 ? "lower" : "upper"},
                 {"value", b.value}});
  return a;
}

ordered_json history_detail(const std::vector<IkIteration>& history) {
  ordered_json a = ordered_json::array();
  for (const IkIteration& it : history)
    a.push_back({{"objective", it.objective},
                 {"target_objective", it.target_objective},
                 {"step_norm", it.step_norm},
                 {"weight", it.weight},
                 {"damping", it.damping},
                 {"statics_solves", it.statics_solves},
                 {"newton_iterations", it.newton_iterations}});
  return a;
}

void write_scene_or_members(JsonObjectWriter& o, const OutputData& d) {
  if (d.scene_members) d.scene_members(o);
  else write_embedded_scene(o, *d.scene);
}

} // namespace

const char* ik_outcome(const IkResult& result) {
  return result.reachable ? "reached" : result.converged ? "stationary" : "iteration-limit";
}

Eigen::VectorXd handle_angles_degrees(const Eigen::VectorXd& u, const Model& model, bool wrapped) {
  std::vector<double> angles;
  for (const auto& slots : model.controls.handles)
    if (slots.movable()) {
      const double theta = wrapped ? wrap_angle(u[slots.angle]) : u[slots.angle];
      angles.push_back(theta * (180.0 / std::numbers::pi));
    }
  return Eigen::Map<const Eigen::VectorXd>(angles.data(), static_cast<Eigen::Index>(angles.size()));
}

ordered_json actuators_json(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  ordered_json list = ordered_json::array();
  std::vector<int> per_kind(actuator_kinds().size(), 0);
  for (std::size_t a = 0; a < model.actuator_specs.size(); ++a) {
    const ActuatorSpec& spec = model.actuator_specs[a];
    const ActuatorKind& kind = *spec.kind();
    ordered_json entry;
    entry["kind"] = kind.name;
    entry["index"] = per_kind[static_cast<std::size_t>(actuator_kind_index(kind))]++;
    ordered_json controls = ordered_json::object();
    if (a < model.controls.actuators.size())
      for (const int k : model.controls.actuators[a])
        if (k >= 0 && k < u.size()) controls[model.controls.specs[static_cast<std::size_t>(k)].name] = u[k];
    entry["controls"] = std::move(controls);
    for (const ActuatorMeasure& m : kind.measures) entry[m.name] = m.value(spec, x);
    list.push_back(std::move(entry));
  }
  return list;
}

ordered_json ik_result_json(const IkRecord& record, const std::vector<std::string>& fields) {
  const Scene& scene = *record.scene;
  const Model& model = *record.model;
  const IkResult& result = *record.result;
  const IkSettings& settings = record.settings;
  const RigidFit fit = rigid_fit(model, result.x);
  const StretchExtremes stretch = principal_stretch_extremes(model, result.x);
  std::vector<Eigen::Vector2d> features;
  for (const Feature& f : scene.features) features.push_back(f.position(result.x));
  ordered_json history = ordered_json::array();
  for (const IkIteration& it : result.history) history.push_back(it.objective);

  ordered_json j;
  j["control"] = vector_to_json(result.u);
  j["positions"] = positions_to_json(result.x);
  if (!fields.empty()) j["fields"] = fields_to_json(cell_fields(model, result.x), fields);
  j["objective"] = result.objective;
  j["max_feature_error"] = result.max_feature_error;
  j["iterations"] = result.iterations;
  j["converged"] = result.converged;
  j["reachable"] = result.reachable;
  j["outcome"] = ik_outcome(result);
  j["handle_angles_degrees"] = vector_to_json(handle_angles_degrees(result.u, model, true));
  j["max_stretch"] = {{"value", stretch.max_stretch},
                      {"triangle", stretch.max_triangle},
                      {"threshold", record.max_stretch_threshold},
                      {"exceeded", stretch.max_stretch > record.max_stretch_threshold}};
  j["active_bounds"] = active_bounds_json(result.active_bounds, model);
  j["message"] = result.message;
  if (!result.start_note.empty()) j["initial_statics"] = result.start_note;
  j["history"] = std::move(history);
  j["history_detail"] = history_detail(result.history);
  j["method"] = to_string(settings.method);
  j["gradient"] = to_string(settings.gradient);
  j["regularizer"] = {{"kind", to_string(settings.regularizer.kind)},
                      {"weight", settings.regularizer.weight},
                      {"continuation", settings.regularizer.continuation}};
  j["features"] = points_to_json(features);
  j["targets"] = points_to_json(scene.targets);
  if (!model.actuator_specs.empty()) j["actuators"] = actuators_json(model, result.x, result.u);
  j["rigid_fit"] = {{"angle", fit.angle},
                    {"rms", std::sqrt(fit.mean_square)},
                    {"translation", ordered_json::array({fit.translation.x(), fit.translation.y()})}};
  j["time_ms"] = record.time_ms;
  j["scene"] = ordered_json::parse(scene_to_json(scene));
  return j;
}

void write_embedded_scene(JsonObjectWriter& o, const Scene& scene) {
  // scene_to_json's text, indented to its depth here: what json_text_at of the parsed scene
  // gives, without parsing it back into a tree and writing it again (3 times faster at 200k
  // triangles). A newline only ever appears between values in that text (never in a string,
  // where JSON escapes it), so indenting after each newline is exact.
  const std::string text = scene_to_json(scene);
  const std::string pad(static_cast<std::size_t>(o.indent()), ' ');
  Sink& w = o.key("scene");
  std::size_t begin = 0;
  const std::size_t end = text.size() - (text.empty() || text.back() != '\n' ? 0 : 1);
  while (begin < end) {
    const std::size_t newline = std::min(text.find('\n', begin), end);
    w.write(text.data() + begin, newline - begin);
    if (newline < end) {
      w.write("\n");
      w.write(pad);
    }
    begin = newline + 1;
  }
}

/// The table's .json writer: a statics result (or a state), a time series or an IK record.
void write_json_output(const OutputData& d, const OutputTarget& target) {
  AtomicFile f(target);
  if (d.content == ik_result) {
    if (d.ik == nullptr) throw InputError(target.path, "no IK result to write");
    f.write(json_text(ik_result_json(*d.ik, d.json_fields)));
  } else if (d.content == time_series) {
    if (d.series == nullptr) throw InputError(target.path, "no time series to write");
    const TimeSeries& s = *d.series;
    // The layout of the CLI's streamed frames file: frame objects four spaces deep.
    f.write("{\n  \"timestep\": " + json_text_at(ordered_json(s.timestep), 2) + ",\n  \"frames\": [\n");
    for (std::size_t k = 0; k < s.positions.size(); ++k) {
      f.write(k ? ",\n    " : "    ");
      JsonObjectWriter frame(f, 4);
      frame.member("time", k < s.times.size() ? s.times[k] : static_cast<double>(k) * s.timestep);
      write_positions_json(frame.key("positions"), s.positions[k], frame.indent());
      if (k < s.controls.size()) write_numbers_json(frame.key("control"), s.controls[k]);
      if (!d.json_fields.empty())
        write_fields_json(frame.key("fields"), cell_fields(*d.model, s.positions[k]), d.json_fields, frame.indent());
      frame.close();
    }
    f.write("\n  ]");
    JsonObjectWriter rest(f, 0, JsonObjectWriter::continuing);
    write_numbers_json(rest.key("control"), d.u);
    for (const auto& [key, value] : d.summary.items()) rest.member(key, value);
    write_scene_or_members(rest, d);
    rest.close();
    f.write("\n");
  } else {
    JsonObjectWriter j(f);
    write_positions_json(j.key("positions"), d.x, j.indent());
    write_numbers_json(j.key("control"), d.u);
    if (!d.json_fields.empty())
      write_fields_json(j.key("fields"), cell_fields(*d.model, d.x), d.json_fields, j.indent());
    if (!d.model->actuator_specs.empty()) j.member("actuators", actuators_json(*d.model, d.x, d.u));
    for (const auto& [key, value] : d.summary.items()) j.member(key, value);
    write_scene_or_members(j, d);
    j.close();
    f.write("\n");
  }
  f.commit();
}

} // namespace softmanip::io
