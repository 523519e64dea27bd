// Every registered actuator kind against the same checks, with no code of its own here: its
// example entry (ActuatorKind::example_json, on the default bar) parses, validates and round-trips
// through JSON; its term's gradient, Hessian and mixed derivative ∂(∇E)/∂u match finite
// differences; its controls agree with the control layout; it has a draw style and finite
// measures, which the VTU and JSON outputs carry; and every IK gradient path agrees with finite differences of the objective with its
// controls active. A kind added to the table (src/actuators/registry.cpp) is tested here by that.

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/energy/energy.hpp"
#include "softmanip/ik/ik.hpp"
#include "softmanip/io/writers.hpp"
#include "softmanip/render/render.hpp"

#include "test_util.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <set>
#include <string>

using namespace softmanip;

namespace {

/// The default bar with the kind's example entry as its only actuator, the handles moved a little
/// and the actuator's controls at the kind's example value.
Scene example_scene(const ActuatorKind& kind) {
  const std::string doc = std::string("{\"") + kind.json_key + "\": [" + kind.example_json + "]}";
  Scene s = parse_scene(doc);
  const ControlLayout layout = make_control_layout(s);
  const Eigen::VectorXd handles = test::random_control(s.num_handles(), 11);
  for (int h = 0; h < s.num_handles(); ++h) {
    const auto& slot = layout.handles[h];
    if (!slot.movable()) continue;
    s.control[slot.translation] = 0.3 * handles[2 * h];
    s.control[slot.translation + 1] = 0.3 * handles[2 * h + 1];
    s.control[slot.angle] = 0.3 * handles[2 * s.num_handles() + h];
  }
  for (int k : layout.actuators.at(0)) s.control[k] = kind.example_control;
  validate_scene(s);
  return s;
}

/// The local controls u_a of actuator a, and its energy, gradient, Hessian and mixed derivative in
/// the whole configuration x (2N), summed over its elements through its stencils.
struct TermEval {
  double value = 0.0;
  Eigen::VectorXd gradient;
  Eigen::MatrixXd hessian, mixed;
};

TermEval evaluate_term(const Actuator& act, const Eigen::VectorXd& x, const Eigen::VectorXd& ua) {
  const Eigen::Index n = x.size();
  TermEval t;
  t.gradient = Eigen::VectorXd::Zero(n);
  t.hessian = Eigen::MatrixXd::Zero(n, n);
  t.mixed = Eigen::MatrixXd::Zero(n, ua.size());
  for (int e = 0; e < act.num_elements(); ++e) {
    const std::vector<int>& nodes = act.element_nodes(e);
    Eigen::VectorXd q(2 * nodes.size());
    for (size_t i = 0; i < nodes.size(); ++i) q.segment<2>(2 * i) = node(x, nodes[i]);
    ElementEval out;
    act.evaluate(e, q, ua, out, true, true, true);
    t.value += out.value;
    for (size_t i = 0; i < nodes.size(); ++i) {
      t.gradient.segment<2>(2 * nodes[i]) += out.gradient.segment<2>(2 * i);
      t.mixed.middleRows<2>(2 * nodes[i]) += out.control_jacobian.middleRows<2>(2 * i);
      for (size_t j = 0; j < nodes.size(); ++j)
        t.hessian.block<2, 2>(2 * nodes[i], 2 * nodes[j]) += out.hessian.block<2, 2>(2 * i, 2 * j);
    }
  }
  return t;
}

class KindConformance : public ::testing::TestWithParam<size_t> {
protected:
  const ActuatorKind& kind() const { return *actuator_kinds()[GetParam()]; }
};

std::string kind_name(const ::testing::TestParamInfo<size_t>& info) { return actuator_kinds()[info.param]->name; }

} // namespace

TEST_P(KindConformance, TableEntryIsComplete) {
  const ActuatorKind& k = kind();
  for (const char* text : {k.name, k.json_key, k.description, k.control_word, k.work_name, k.work_symbol,
                           k.style.label, k.example_json})
    ASSERT_TRUE(text && *text) << "an empty text in the entry of '" << k.name << "'";
  EXPECT_TRUE(k.parse && k.validate && k.write && k.controls && k.make);
  EXPECT_EQ(find_actuator_kind(k.name), &k);
  EXPECT_EQ(actuator_kind_index(k), static_cast<int>(GetParam()));
  for (double c : k.style.color) {
    EXPECT_GE(c, 0.0);
    EXPECT_LE(c, 1.0);
  }
  // Names and keys are unique across the table (the scene's keys, Python's .kind).
  std::set<std::string> names, keys;
  for (const ActuatorKind* other : actuator_kinds()) names.insert(other->name), keys.insert(other->json_key);
  EXPECT_EQ(names.size(), actuator_kinds().size());
  EXPECT_EQ(keys.size(), actuator_kinds().size());
  // The pictures' style table carries the kind's color under its name (Python's plot reads it).
  bool styled = false;
  for (const auto& [name, rgb] : render_style().colors)
    if (name == k.name) styled = rgb[0] == k.style.color[0] && rgb[1] == k.style.color[1] && rgb[2] == k.style.color[2];
  EXPECT_TRUE(styled);
}

TEST_P(KindConformance, ExampleParsesValidatesAndRoundTripsExactly) {
  const ActuatorKind& k = kind();
  const Scene s = example_scene(k);
  ASSERT_EQ(s.actuators.size(), 1u);
  ASSERT_EQ(s.actuators[0].kind(), &k);
  EXPECT_NO_THROW(k.validate(s.actuators[0], s, std::string("/") + k.json_key + "/0"));
  // The scene through its JSON, twice: the same text (every number written exactly).
  const std::string text = scene_to_json(s);
  EXPECT_NE(text.find(std::string("\"") + k.json_key + "\""), std::string::npos);
  const Scene back = parse_scene(text);
  ASSERT_EQ(back.actuators.size(), 1u);
  EXPECT_EQ(back.actuators[0].kind(), &k);
  EXPECT_EQ(scene_to_json(back), text);
  // The entry alone: write, parse, write gives the same entry.
  const nlohmann::json entry = nlohmann::json::parse(k.write(s.actuators[0]).dump());
  const ActuatorSpec again = k.parse(entry, "/x/0", s);
  EXPECT_EQ(k.write(again).dump(), k.write(s.actuators[0]).dump());
  // A copy of the spec is independent data of the same kind.
  ActuatorSpec copy = s.actuators[0];
  EXPECT_EQ(copy.kind(), &k);
  EXPECT_EQ(k.write(copy).dump(), k.write(s.actuators[0]).dump());
}

TEST_P(KindConformance, BadEntriesAreReportedAtTheirJsonPath) {
  const ActuatorKind& k = kind();
  const std::string key = std::string("/") + k.json_key;
  auto error_path = [&](const std::string& entries) {
    try {
      parse_scene(std::string("{\"") + k.json_key + "\": " + entries + "}");
    } catch (const InputError& e) {
      return e.path;
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error_path("{}"), key);                 // not a list
  EXPECT_EQ(error_path("[" + std::string(k.example_json) + ", 42]"), key + "/1"); // not an object
  nlohmann::json typo = nlohmann::json::parse(k.example_json);
  typo["bogus_key"] = 1;
  EXPECT_EQ(error_path("[" + typo.dump() + "]"), key + "/0/bogus_key");
}

TEST_P(KindConformance, TermDerivativesMatchFiniteDifferences) {
  const ActuatorKind& k = kind();
  const Scene s = example_scene(k);
  const Model m = build_model(s);
  ASSERT_EQ(m.actuators.size(), 1u);
  const Actuator& act = *m.actuators[0];
  EXPECT_EQ(&act.kind_info(), &k);
  const std::vector<int>& slots = m.controls.actuators[0];
  Eigen::VectorXd ua(slots.size());
  for (size_t c = 0; c < slots.size(); ++c) ua[c] = s.control[slots[c]];
  const Eigen::VectorXd x = test::perturbed(m.rest, 0.004);
  const TermEval t = evaluate_term(act, x, ua);
  ASSERT_TRUE(std::isfinite(t.value));
  ASSERT_GT(t.gradient.norm(), 0.0) << "the example does nothing at its example control";
  EXPECT_LT((t.hessian - t.hessian.transpose()).norm(), 1e-12 * (1.0 + t.hessian.norm()));

  const double h = 1e-6;
  Eigen::VectorXd fd_gradient(x.size());
  Eigen::MatrixXd fd_hessian(x.size(), x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h, xm[i] -= h;
    const TermEval p = evaluate_term(act, xp, ua), q = evaluate_term(act, xm, ua);
    fd_gradient[i] = (p.value - q.value) / (2 * h);
    fd_hessian.col(i) = (p.gradient - q.gradient) / (2 * h);
  }
  EXPECT_LT((fd_gradient - t.gradient).norm(), 1e-6 * (1.0 + t.gradient.norm()));
  EXPECT_LT((fd_hessian - t.hessian).norm(), 1e-5 * (1.0 + t.hessian.norm()));
  for (Eigen::Index c = 0; c < ua.size(); ++c) {
    Eigen::VectorXd up = ua, um = ua;
    const double hu = 1e-6 * (1.0 + std::abs(ua[c]));
    up[c] += hu, um[c] -= hu;
    const Eigen::VectorXd fd = (evaluate_term(act, x, up).gradient - evaluate_term(act, x, um).gradient) / (2 * hu);
    EXPECT_LT((fd - t.mixed.col(c)).norm(), 1e-6 * (1.0 + t.mixed.norm())) << "control " << c;
  }
  // The model's assembly places the term's value and mixed derivative at the layout's slots.
  const HessianLayout layout = make_hessian_layout(m);
  const Energy term(m, layout, s.control, nullptr, term_actuators);
  EXPECT_NEAR(term.value(x), t.value, 1e-12 * (1.0 + std::abs(t.value)));
  const Eigen::MatrixXd D = term.gradient_control_jacobian(x);
  for (size_t c = 0; c < slots.size(); ++c)
    EXPECT_LT((D.col(slots[c]) - t.mixed.col(static_cast<Eigen::Index>(c))).norm(), 1e-12 * (1.0 + t.mixed.norm()));
}

TEST_P(KindConformance, ControlsAgreeWithTheLayout) {
  const ActuatorKind& k = kind();
  const Scene s = example_scene(k);
  const ControlLayout L = make_control_layout(s);
  const std::vector<ControlSpec> own = k.controls(s.actuators[0], 0);
  const Model m = build_model(s);
  ASSERT_GE(own.size(), 1u);
  ASSERT_EQ(m.actuators[0]->controls().size(), own.size());
  ASSERT_EQ(L.actuators.size(), 1u);
  ASSERT_EQ(L.actuators[0].size(), own.size());
  int handle_controls = 0;
  for (const auto& slot : L.handles) handle_controls += slot.movable() ? 3 : 0;
  EXPECT_EQ(L.size(), handle_controls + static_cast<int>(own.size()));
  std::set<std::string> names;
  for (size_t c = 0; c < own.size(); ++c) {
    const int slot = L.actuators[0][c];
    EXPECT_EQ(slot, handle_controls + static_cast<int>(c)) << "actuator controls follow the handles', in order";
    const ControlSpec& spec = L.specs[static_cast<size_t>(slot)];
    EXPECT_EQ(spec.name, own[c].name);
    EXPECT_EQ(spec.name, m.actuators[0]->controls()[c].name);
    EXPECT_EQ(spec.unit, own[c].unit);
    EXPECT_FALSE(spec.unit.empty());
    EXPECT_EQ(spec.group, ControlGroup::actuator);
    EXPECT_EQ(L.lower[slot], own[c].range.lower);
    EXPECT_EQ(L.upper[slot], own[c].range.upper);
    EXPECT_LE(own[c].range.lower, k.example_control);
    EXPECT_GE(own[c].range.upper, k.example_control);
    EXPECT_NE(spec.name.find(k.name), std::string::npos) << spec.name;
    names.insert(spec.name);
  }
  EXPECT_EQ(names.size(), own.size());
  // The example's range is bounded somewhere: the layout reports it, and u outside is refused.
  EXPECT_TRUE(L.bounded());
  Scene out = s;
  const int first = L.actuators[0][0];
  out.control[first] = std::isfinite(L.upper[first]) ? L.upper[first] + 1.0 : L.lower[first] - 1.0;
  EXPECT_THROW(validate_scene(out), InputError);
}

TEST_P(KindConformance, DrawStyleAndMeasures) {
  const ActuatorKind& k = kind();
  const Scene s = example_scene(k);
  const Model m = build_model(s);
  const Eigen::VectorXd x = test::perturbed(m.rest, 0.004);
  const std::vector<Eigen::Vector2d> line = m.actuators[0]->polyline(x);
  ASSERT_GE(line.size(), k.style.closed ? 3u : 2u);
  for (const Eigen::Vector2d& p : line) EXPECT_TRUE(p.allFinite());
  EXPECT_EQ(m.actuators[0]->closed(), k.style.closed);
  EXPECT_STREQ(m.actuators[0]->kind(), k.name);
  for (const ActuatorMeasure& measure : k.measures) {
    EXPECT_TRUE(measure.name && *measure.name && measure.unit && *measure.unit);
    EXPECT_TRUE(std::isfinite(measure.value(s.actuators[0], m.rest)));
    EXPECT_TRUE(std::isfinite(measure.value(s.actuators[0], x)));
  }
  // The pictures draw it: the same picture without actuators differs.
  const std::string with = testing::TempDir() + "/conformance_" + k.name + ".png";
  const std::string without = testing::TempDir() + "/conformance_" + k.name + "_none.png";
  RenderOptions options;
  options.width = 400, options.height = 240;
  render_scene(s, m, x, s.control, with, options);
  options.draw_actuators = false;
  render_scene(s, m, x, s.control, without, options);
  EXPECT_NE(test::slurp(with), test::slurp(without));
  std::remove(with.c_str());
  std::remove(without.c_str());
}

TEST_P(KindConformance, OutputsCarryTheMeasures) {
  const ActuatorKind& k = kind();
  const Scene s = example_scene(k);
  const Model m = build_model(s);
  const Eigen::VectorXd x = test::perturbed(m.rest, 0.004);
  io::OutputData data = io::OutputData::of(io::state, s, m, x, s.control);
  // VTU: one field-data value per measure, "<kind>_0_<measure>", with the measure's value at x.
  const std::string vtu = testing::TempDir() + "/conformance_" + k.name + ".vtu";
  io::write_output(vtu, data);
  const std::string text = test::slurp(vtu);
  std::remove(vtu.c_str());
  for (const ActuatorMeasure& measure : k.measures) {
    const std::string key = std::string("Name=\"") + k.name + "_0_" + measure.name + "\"";
    const std::size_t at = text.find(key);
    ASSERT_NE(at, std::string::npos) << key;
    const std::size_t open = text.find('>', at) + 1;
    EXPECT_NEAR(std::stod(text.substr(open, text.find('<', open) - open)), measure.value(s.actuators[0], x),
                1e-15 * (1.0 + std::abs(measure.value(s.actuators[0], x))));
  }
  // JSON: "actuators" names the kind, its controls with their values in u, and the measures.
  const std::string json = testing::TempDir() + "/conformance_" + k.name + ".json";
  data.content = io::equilibrium; // a statics result (a plain state has no JSON of its own)
  io::write_output(json, data);
  const nlohmann::json j = nlohmann::json::parse(test::slurp(json));
  std::remove(json.c_str());
  ASSERT_EQ(j.at("actuators").size(), 1u);
  const nlohmann::json& a = j["actuators"][0];
  EXPECT_EQ(a.at("kind"), k.name);
  EXPECT_EQ(a.at("index"), 0);
  ASSERT_EQ(a.at("controls").size(), m.controls.actuators[0].size());
  for (const int c : m.controls.actuators[0])
    EXPECT_EQ(a["controls"].at(m.controls.specs[static_cast<size_t>(c)].name).get<double>(), s.control[c]);
  for (const ActuatorMeasure& measure : k.measures)
    EXPECT_DOUBLE_EQ(a.at(measure.name).get<double>(), measure.value(s.actuators[0], x));
}

TEST_P(KindConformance, IkGradientPathsAgreeWithFiniteDifferences) {
  const ActuatorKind& k = kind();
  const Scene s = example_scene(k);
  const Model model = build_model(s);
  IkTargets goal{s.features, s.targets};
  for (auto& t : goal.targets) t += Eigen::Vector2d(0.05, -0.08); // a non-trivial objective
  StaticsWorkspace ws(model);
  const NewtonSettings newton;
  const Equilibrium eq = solve_equilibrium(model, s.control, model.rest, ws, newton);
  ASSERT_TRUE(eq.ok) << eq.message;
  RegularizerSettings reg;
  const GradientContext ctx{model, goal, reg, 0.0, eq, ws, newton, 1e-6};
  const Eigen::VectorXd ref = objective_gradient_u(ctx, GradientPath::fd_objective);
  ASSERT_GT(ref.norm(), 1e-6);
  const std::vector<int>& slots = model.controls.actuators[0];
  for (int c : slots) ASSERT_GT(std::abs(ref[c]), 1e-9 * ref.norm()) << "the objective ignores " << model.controls.specs[c].name;
  int paths = 0;
  for (GradientPath p : {GradientPath::fd_pieces, GradientPath::analytic_dOdx, GradientPath::solve_dxdu,
                         GradientPath::analytic, GradientPath::adjoint}) {
    if (!gradient_path_supported(model, p)) continue;
    ++paths;
    const Eigen::VectorXd g = objective_gradient_u(ctx, p);
    EXPECT_LT((g - ref).norm(), 2e-5 * ref.norm()) << to_string(p) << "\n g   = " << g.transpose()
                                                   << "\n ref = " << ref.transpose();
    for (int c : slots)
      EXPECT_NEAR(g[c], ref[c], 1e-4 * std::abs(ref[c]) + 2e-6 * ref.norm()) << to_string(p) << ", "
                                                                               << model.controls.specs[c].name;
  }
  EXPECT_GE(paths, 3);
}

INSTANTIATE_TEST_SUITE_P(Registered, KindConformance, ::testing::Range<size_t>(0, actuator_kinds().size()), kind_name);
