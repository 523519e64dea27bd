// softmanip_validate: runs every validation case (validation/cases.hpp), including the slow ones,
// and writes docs/validation.md (from the template validation/report.md.in) and the PNG plots under
// docs/validation/.
//
//   softmanip_validate [--quick] [--output-dir DIR] [--template FILE]
//
// DIR defaults to <source>/docs, so `./build/validation/softmanip_validate` regenerates the
// committed report. --quick skips the finest meshes (for a fast look; do not commit its output).

#include "cases.hpp"
#include "plot.hpp"

#include "softmanip/solve/app_solver.hpp"
#include "softmanip/core/memory.hpp"
#include "softmanip/energy/energy.hpp"
#include "softmanip/render/render.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef SOFTMANIP_SOURCE_DIR
#define SOFTMANIP_SOURCE_DIR "."
#endif

using namespace softmanip;
using namespace softmanip::validation;
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
std::string sci(double v, int digits = 2) {
  if (v == 0.0) return "0";
  char f[16];
  std::snprintf(f, sizeof f, "%%.%de", digits);
  std::string s = fmt(f, v);
  // 1.23e-05 → 1.23e-5
  const auto e = s.find('e');
  if (e != std::string::npos) {
    std::string mant = s.substr(0, e), ex = s.substr(e + 1);
    const bool neg = ex[0] == '-';
    ex = ex.substr(ex[0] == '-' || ex[0] == '+' ? 1 : 0);
    while (ex.size() > 1 && ex[0] == '0') ex.erase(0, 1);
    s = mant + "e" + (neg ? "-" : "") + ex;
  }
  return s;
}
std::string fix(double v, int digits) {
  char f[16];
  std::snprintf(f, sizeof f, "%%.%df", digits);
  return fmt(f, v);
}
std::string pct(double v, int digits = 2) { return fix(100.0 * v, digits) + " %"; }
std::string yes(bool b) { return b ? "yes" : "**no**"; }
std::string status(bool ok) { return ok ? "pass" : "**FAIL**"; }
std::string secs(double s) { return s < 10 ? fix(s, 3) + " s" : fix(s, 1) + " s"; }

struct Table {
  explicit Table(std::vector<std::string> h) : header(std::move(h)) {}
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  static std::string cell(const std::string& c) { // a literal '|' would end the cell
    std::string out;
    for (char ch : c) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
    return out;
  }
  std::string md() const {
    std::ostringstream o;
    o << "|";
    for (const auto& h : header) o << " " << cell(h) << " |";
    o << "\n|";
    for (size_t i = 0; i < header.size(); ++i) o << (i == 0 ? "---" : "---:") << "|";
    o << "\n";
    for (const auto& r : rows) {
      o << "|";
      for (const auto& c : r) o << " " << cell(c) << " |";
      o << "\n";
    }
    return o.str();
  }
};

/// Observed order between two levels: log(e₁/e₂)/log(h₁/h₂).
double order(double e1, double e2, double h1, double h2) { return std::log(std::abs(e1 / e2)) / std::log(h1 / h2); }

/// Richardson from three levels with constant refinement ratio: returns {limit, observed order}.
std::pair<double, double> richardson(double d1, double d2, double d3, double ratio) {
  const double r = (d2 - d1) / (d3 - d2);
  return {d3 + (d3 - d2) / (r - 1.0), std::log(r) / std::log(ratio)};
}

struct Report {
  std::map<std::string, std::string> values;
  struct Check {
    std::string what, reference, measured, tolerance;
    bool ok;
  };
  std::vector<Check> checks;
  std::vector<std::pair<std::string, double>> timings;
  void set(const std::string& k, const std::string& v) { values[k] = v; }
  void check(std::string what, std::string reference, std::string measured, std::string tolerance, bool ok) {
    checks.push_back({std::move(what), std::move(reference), std::move(measured), std::move(tolerance), ok});
  }
};

struct Options {
  bool quick = false;
  fs::path output_dir = fs::path(SOFTMANIP_SOURCE_DIR) / "docs";
  fs::path template_file = fs::path(SOFTMANIP_SOURCE_DIR) / "validation" / "report.md.in";
  std::string pictures_of; ///< run this section only, for its pictures (no report)
};

// ─────────────────────────────────────── 1. patch tests ───────────────────────────────────────

void patch_section(Report& R, const Options& o, const fs::path& img) {
  const auto t0 = Clock::now();
  PatchSetup exact;
  Table t{{"F", "J", "converged", "Newton its (solves)", "max interior error", "/ max displacement", "max boundary error",
           "E_FEM", "area·Ψ(F)", "rel. difference"}};
  double worst = 0, worst_energy = 0;
  bool all_converged = true;
  PatchResult picture;
  for (const auto& c : patch_cases()) {
    const PatchResult r = run_patch(c, exact);
    all_converged = all_converged && r.converged;
    worst = std::max(worst, r.relative_interior_error());
    worst_energy = std::max(worst_energy, r.energy_relative_error());
    t.rows.push_back({r.name, fix(r.F.determinant(), 4), yes(r.converged),
                      std::to_string(r.newton_iterations) + " (" + std::to_string(r.solves) + ")", sci(r.interior_error),
                      sci(r.relative_interior_error()), sci(r.boundary_error), fmt("%.10g", r.energy),
                      fmt("%.10g", r.energy_expected), sci(r.energy_relative_error())});
    if (c.name.rfind("rotation", 0) == 0) picture = r;
  }
  R.set("PATCH_TABLE", t.md());
  R.set("PATCH_MESH", std::to_string(picture.nodes) + " nodes and " + std::to_string(picture.triangles) + " triangles");
  R.check("Patch tests, 6 deformation gradients", "x_i = F X_i + c", "max interior error / max displacement " + sci(worst),
          "1e-8", all_converged && worst <= 1e-8);
  R.check("Patch tests: energy", "area · Ψ(F)", "max rel. difference " + sci(worst_energy), "1e-10", worst_energy <= 1e-10);

  Table p{{"F", "k / μ", "max boundary error", "predicted max ‖P ñ_i‖/k", "max interior error", "rel. energy error"}};
  for (double k : {1e6, 1e7}) {
    PatchSetup plain;
    plain.mode = BoundaryMode::plain;
    plain.pin_stiffness = k;
    for (const auto& c : patch_cases()) {
      const PatchResult r = run_patch(c, plain);
      p.rows.push_back({r.name, sci(k / plain.material.mu(), 0), sci(r.boundary_error), sci(r.predicted_boundary_error),
                        sci(r.interior_error), sci(r.energy_relative_error())});
    }
  }
  R.set("PATCH_PLAIN_TABLE", p.md());

  // The library's exact pins (pin_mode "exact"): the same boundary values as Dirichlet conditions.
  Table e{{"F", "converged", "Newton its", "max interior error", "/ max displacement", "max boundary error",
           "rel. energy error"}};
  PatchSetup pins;
  pins.mode = BoundaryMode::pins;
  double worst_pins = 0;
  bool pins_converged = true;
  for (const auto& c : patch_cases()) {
    const PatchResult r = run_patch(c, pins);
    pins_converged = pins_converged && r.converged;
    worst_pins = std::max({worst_pins, r.relative_interior_error(), r.boundary_error});
    e.rows.push_back({r.name, yes(r.converged), std::to_string(r.newton_iterations), sci(r.interior_error),
                      sci(r.relative_interior_error()), sci(r.boundary_error), sci(r.energy_relative_error())});
  }
  R.set("PATCH_PINS_TABLE", e.md());
  R.check("Patch tests with exact pins (pin_mode \"exact\")", "x_i = F X_i + c",
          "max interior error / max displacement " + sci(worst_pins), "1e-8", pins_converged && worst_pins <= 1e-8);

  // Picture of the irregular mesh, deformed by the rotation × stretch case.
  const Scene scene = patch_scene(exact);
  const Model model = build_model(scene);
  RenderOptions ro;
  ro.width = 900;
  ro.height = 700;
  ro.draw_handles = false;
  ro.draw_pins = false;
  // Ψ is the same in every triangle (that is the test), so the picture shows what varies: the
  // error ‖x_i − (F X_i + c)‖ / max displacement (per triangle, the largest of its nodes), on a log
  // scale, over the rest shape's outline.
  const Eigen::Matrix2d F = picture.F;
  Eigen::VectorXd err(static_cast<Eigen::Index>(model.triangles.size()));
  for (size_t t = 0; t < model.triangles.size(); ++t) {
    double e = 0.0;
    for (int i : model.triangles[t])
      e = std::max(e, (node(picture.x, i) - (F * node(model.rest, i) + exact.translation)).norm());
    err[static_cast<Eigen::Index>(t)] = std::max(e / picture.max_displacement, 1e-17); // exact zeros: the floor
  }
  ro.field = err;
  ro.field_label = "node error / max displ.";
  ro.field_unit = "";
  ro.color_scale.log = true;
  ro.draw_rest = true;
  ro.title = "patch test: x = F X + c (rotation x stretch), error at round-off";
  render_scene(scene, model, picture.x, picture.u, (img / "patch_deformed.png").string(), ro);
  ro = RenderOptions{};
  ro.width = 900;
  ro.height = 700;
  ro.draw_handles = false;
  ro.title = "patch test mesh at rest (pins on every boundary node)";
  ro.color_by_energy = false;
  render_scene(scene, model, model.rest, Eigen::VectorXd::Zero(model.num_controls()), (img / "patch_mesh.png").string(), ro);
  R.timings.push_back({"1. patch tests (6 exact + 12 plain-pin + 6 exact-pin runs, 2 pictures)", since(t0)});
  (void)o;
}

// ─────────────────────────────────────── 2. uniaxial ───────────────────────────────────────

void uniaxial_section(Report& R, const fs::path& img) {
  const auto t0 = Clock::now();
  UniaxialSetup setup;
  const std::vector<double> lambdas{1.0 + 1e-6, 1.001, 1.01, 1.05, 1.1, 1.2, 1.35, 1.5, 1.75, 2.0};
  const auto pts = run_uniaxial(lambdas, setup);
  Table t{{"λ", "λ₂(λ) closed form", "P₁₁/μ closed form", "λ FEM", "λ₂ FEM", "rel. error λ", "rel. error λ₂", "|U₁₂|", "rotation",
           "inhomogeneity", "pin reaction / (P₁₁H)", "Newton its"}};
  double worst = 0, worst_inh = 0, worst_pin = 0;
  bool conv = true;
  for (const auto& p : pts) {
    conv = conv && p.converged;
    worst = std::max({worst, p.stretch_error(), p.lateral_error()});
    worst_inh = std::max(worst_inh, p.inhomogeneity);
    worst_pin = std::max(worst_pin, p.pin_reaction);
    t.rows.push_back({fmt("%.7g", p.lambda), fix(p.lambda2, 10), fix(p.traction / setup.material.mu(), 10), fix(p.lambda_fem, 12),
                      fix(p.lambda2_fem, 12), sci(p.stretch_error()), sci(p.lateral_error()), sci(p.shear_fem), sci(p.rotation),
                      sci(p.inhomogeneity), sci(p.pin_reaction), std::to_string(p.iterations)});
  }
  R.set("UNIAXIAL_TABLE", t.md());
  R.check("Uniaxial tension, λ up to 2", "λ₂(λ), P₁₁(λ) closed form", "max rel. error " + sci(worst), "1e-6",
          conv && worst <= 1e-6);
  const Moduli2D e = small_strain_moduli(setup.material);
  const auto& s = pts.front();
  const double E_num = s.traction / (s.lambda_fem - 1.0), nu_num = -(s.lambda2_fem - 1.0) / (s.lambda_fem - 1.0);
  Table m{{"", "formula", "FEM at λ − 1 = 10⁻⁶", "rel. difference"}};
  m.rows.push_back({"E₂ = 4μ(μ+κ)/(2μ+κ)", fmt("%.6f", e.E), fmt("%.6f", E_num), sci(E_num / e.E - 1.0)});
  m.rows.push_back({"ν₂ = κ/(2μ+κ)", fmt("%.8f", e.nu), fmt("%.8f", nu_num), sci(nu_num / e.nu - 1.0)});
  R.set("MODULI_TABLE", m.md());
  R.check("Small-strain moduli E₂, ν₂", "4μ(μ+κ)/(2μ+κ), κ/(2μ+κ)",
          "rel. differences " + sci(std::abs(E_num / e.E - 1.0)) + ", " + sci(std::abs(nu_num / e.nu - 1.0)), "1e-5 (O(ε) = 1e-6 expected)",
          std::abs(E_num / e.E - 1.0) < 1e-5 && std::abs(nu_num / e.nu - 1.0) < 1e-5);
  R.set("UNIAXIAL_MATERIAL", "μ = " + fmt("%g", setup.material.mu()) + ", κ = " + fmt("%g", setup.material.kappa()));

  Series curve{"P₁₁/μ closed form"}, lat{"λ₂ closed form"}, fem{"P₁₁/μ applied, at FEM λ"}, fem2{"λ₂ FEM"};
  for (int i = 0; i <= 200; ++i) {
    const double l = 1.0 + 1.05 * i / 200.0;
    curve.x.push_back(l);
    curve.y.push_back(uniaxial_traction(l, setup.material) / setup.material.mu());
    lat.x.push_back(l);
    lat.y.push_back(lateral_stretch(l, setup.material));
  }
  for (const auto& p : pts) {
    fem.x.push_back(p.lambda_fem);
    fem.y.push_back(p.traction / setup.material.mu());
    fem2.x.push_back(p.lambda_fem);
    fem2.y.push_back(p.lambda2_fem);
  }
  fem.line = fem2.line = false;
  fem.markers = fem2.markers = true;
  fem.color = 0, curve.color = 0, fem2.color = 1, lat.color = 1;
  lat.dashed = true;
  PlotSpec ps{"Uniaxial tension of a free neo-Hookean block (" + R.values["UNIAXIAL_MATERIAL"] + ")", "stretch λ",
              "nominal stress P₁₁/μ, lateral stretch λ₂"};
  ps.legend = LegendPosition::top_left;
  plot_xy({curve, lat, fem, fem2}, ps, (img / "uniaxial.png").string());
  R.timings.push_back({"2. uniaxial tension (10 load levels)", since(t0)});
}

// ─────────────────────────────────────── 3. cantilever ───────────────────────────────────────

void cantilever_section(Report& R, const Options& o, const fs::path& img) {
  const auto t0 = Clock::now();
  const Material mat{};
  const Moduli2D e = small_strain_moduli(mat);
  R.set("CANT_MATERIAL", "μ = κ = " + fmt("%g", mat.mu()) + " (the default scene's material): E₂ = " + fix(e.E, 4) +
                             ", ν₂ = " + fix(e.nu, 6) + ", G = μ = " + fmt("%g", e.G));
  // The exact-solution runs need several solves per mesh (anchor corrections): 33 rows only at L/H = 10.
  std::vector<int> rows10{3, 5, 9, 17}, rows20{3, 5, 9, 17}, handle_rows{3, 5, 9, 17};
  if (!o.quick) rows10.push_back(33), handle_rows.push_back(33);

  std::vector<Series> conv_series;
  // (a) exact 2D elasticity solution prescribed on the clamped end.
  Table a{{"L/H", "rows × columns", "nodes", "h/H", "δ_FEM / δ_exact", "tip error", "order", "max nodal error", "order",
           "even part", "time"}};
  double tg_finest_error = 0, tg_last_order = 0;
  for (double slender : {10.0, 20.0}) {
    const auto& rows = slender == 10.0 ? rows10 : rows20;
    std::vector<CantileverResult> rs;
    Series s{"exact 2D solution prescribed at x = 0, L/H = " + fmt("%g", slender)};
    for (int r : rows) {
      CantileverSpec spec;
      spec.height = 1.0 / slender;
      spec.rows = r;
      spec.clamp = CantileverClamp::exact_tg;
      rs.push_back(run_cantilever(spec));
      const auto& c = rs.back();
      const size_t k = rs.size() - 1;
      a.rows.push_back({fmt("%g", slender), std::to_string(c.rows) + " × " + std::to_string(c.columns), std::to_string(c.nodes),
                        fix(c.h * slender, 4), fix(c.deflection / c.reference(), 6), pct(c.error(), 3),
                        k ? fix(order(rs[k - 1].error(), c.error(), rs[k - 1].h, c.h), 2) : "",
                        pct(c.max_nodal_error, 3),
                        k ? fix(order(rs[k - 1].max_nodal_error, c.max_nodal_error, rs[k - 1].h, c.h), 2) : "",
                        sci(c.even_part, 1), secs(c.seconds)});
      s.x.push_back(c.h * slender);
      s.y.push_back(std::abs(c.error()));
    }
    s.markers = true;
    if (slender == 10.0) {
      s.color = 0;
      tg_finest_error = std::abs(rs.back().error());
      tg_last_order = order(rs[rs.size() - 2].error(), rs.back().error(), rs[rs.size() - 2].h, rs.back().h);
      conv_series.push_back(s); // the max nodal error nearly coincides with the tip error (table)
    } else {
      s.color = 2;
      conv_series.push_back(s);
    }
  }
  R.set("CANT_EXACT_TABLE", a.md());
  R.check("Cantilever with the exact 2D solution on the clamped end, L/H = 10", "Timoshenko–Goodier solution",
          "finest tip error " + pct(tg_finest_error, 3) + ", last observed order " + fix(tg_last_order, 2),
          "order → 2 (≥ 1.8 on the last pair)", tg_last_order >= 1.8);

  // (b), (c) a rigid handle on the first column: tip load and self-weight vs EB and Timoshenko.
  Table b{{"load", "L/H", "rows × columns", "δ_FEM / δ_EB", "δ_FEM / δ_Timoshenko", "error vs Timoshenko", "order", "even part",
           "time"}};
  Table rich{{"load", "L/H", "Richardson limit δ₀ / δ_EB (3 finest)", "observed order", "δ₀ / δ_Timoshenko − 1",
              "δ_Timoshenko / δ_EB", "δ_TG / δ_EB (tip load)", "share of Timoshenko's shear term (δ₀ − δ_EB)/(δ_T − δ_EB)"}};
  double finest_tip10 = 0;
  bool monotone = true;
  for (CantileverLoad load : {CantileverLoad::tip, CantileverLoad::gravity})
    for (double slender : {10.0, 20.0}) {
      const auto& rows = handle_rows;
      std::vector<CantileverResult> rs;
      Series s{std::string(load == CantileverLoad::tip ? "tip load" : "self-weight") + ", handle clamp, vs Timoshenko, L/H = " +
               fmt("%g", slender)};
      for (int r : rows) {
        CantileverSpec spec;
        spec.height = 1.0 / slender;
        spec.rows = r;
        spec.load = load;
        spec.clamp = CantileverClamp::handle;
        rs.push_back(run_cantilever(spec));
        const auto& c = rs.back();
        const size_t k = rs.size() - 1;
        if (k && std::abs(c.error()) >= std::abs(rs[k - 1].error())) monotone = false;
        b.rows.push_back({load == CantileverLoad::tip ? "tip" : "self-weight", fmt("%g", slender),
                          std::to_string(c.rows) + " × " + std::to_string(c.columns), fix(c.deflection / c.euler_bernoulli, 6),
                          fix(c.deflection / c.timoshenko, 6), pct(c.error(), 3),
                          k ? fix(order(rs[k - 1].error(), c.error(), rs[k - 1].h, c.h), 2) : "", sci(c.even_part, 1),
                          secs(c.seconds)});
        s.x.push_back(c.h * slender);
        s.y.push_back(std::abs(c.error()));
      }
      const size_t n = rs.size();
      const auto [limit, p] = richardson(rs[n - 3].deflection, rs[n - 2].deflection, rs[n - 1].deflection, 2.0);
      const double tg = load == CantileverLoad::tip ? 1.0 + 3.0 * rs[0].load * 1.0 / (2.0 * e.G / slender) / rs[0].euler_bernoulli : 0.0;
      rich.rows.push_back({load == CantileverLoad::tip ? "tip" : "self-weight", fmt("%g", slender),
                           fix(limit / rs[0].euler_bernoulli, 6), fix(p, 2), pct(limit / rs[0].timoshenko - 1.0, 3),
                           fix(rs[0].timoshenko / rs[0].euler_bernoulli, 6), tg > 0 ? fix(tg, 6) : "—",
                           pct((limit - rs[0].euler_bernoulli) / (rs[0].timoshenko - rs[0].euler_bernoulli), 0)});
      s.markers = true;
      s.color = load == CantileverLoad::tip ? (slender == 10.0 ? 1 : 4) : (slender == 10.0 ? 3 : 5);
      if (slender == 10.0) conv_series.push_back(s);
      if (load == CantileverLoad::tip && slender == 10.0) {
        for (const auto& c : rs)
          if (c.rows == 17) finest_tip10 = c.error();
      }
    }
  R.set("CANT_HANDLE_TABLE", b.md());
  R.set("CANT_RICHARDSON_TABLE", rich.md());
  R.check("Clamped cantilever, tip load, L/H = 10, 17 × 161 nodes", "Timoshenko (k = 5/6)", "error " + pct(finest_tip10, 2),
          "|error| ≤ 2.5 %, decreasing under refinement", std::abs(finest_tip10) <= 0.025 && monotone);

  // Reference slope 2.
  Series slope{"slope 2"};
  slope.dashed = true;
  slope.color = 7;
  for (double h : {0.5, 1.0 / 32}) {
    slope.x.push_back(h);
    slope.y.push_back(0.35 * std::pow(h / 0.5, 2.0));
  }
  conv_series.push_back(slope);
  PlotSpec ps{"Cantilever, small deflection: tip-deflection error vs element size", "element size h / H",
              "|relative error|"};
  ps.log_x = ps.log_y = true;
  ps.legend = LegendPosition::bottom_right;
  ps.height = 620;
  plot_xy(conv_series, ps, (img / "cantilever_convergence.png").string());

  // (d) Clamp compliance and linearity.
  Table d{{"rows", "δ handle (k = 1e6) / δ exact clamp − 1", "estimate 3E₂H/(4kL(rows−1))"}};
  for (int r : {3, 5, 9, 17}) {
    CantileverSpec spec;
    spec.rows = r;
    const CantileverResult h = run_cantilever(spec);
    spec.clamp = CantileverClamp::exact_zero;
    const CantileverResult x = run_cantilever(spec);
    d.rows.push_back({std::to_string(r), sci(h.deflection / x.deflection - 1.0), sci(3 * e.E * 0.1 / (4 * 1e6 * 1.0 * (r - 1)))});
  }
  Table dk{{"pin stiffness k", "δ handle / δ exact clamp − 1 (rows = 3)",
             "exact clamp (§0) with this k: δ / δ(k = 1e6) − 1", "solves of the anchor correction"}};
  {
    CantileverSpec spec;
    spec.clamp = CantileverClamp::exact_zero;
    const double exact = run_cantilever(spec).deflection;
    for (double k : {1e5, 1e6, 1e7, 1e8}) {
      spec.clamp = CantileverClamp::exact_zero;
      spec.pin_stiffness = k;
      const CantileverResult x = run_cantilever(spec);
      spec.clamp = CantileverClamp::handle;
      dk.rows.push_back({sci(k, 0), sci(run_cantilever(spec).deflection / exact - 1.0), sci(x.deflection / exact - 1.0),
                         std::to_string(x.solves)});
    }
  }
  R.set("CANT_COMPLIANCE_TABLE", d.md() + "\n" + dk.md());
  Table lin{{"δ_EB / L", "δ_FEM / P (rows = 9, L/H = 10), relative to δ_EB/L = 1e-3", "even part"}};
  {
    CantileverSpec spec;
    spec.rows = 9;
    const CantileverResult base = run_cantilever(spec);
    for (double ratio : {1e-4, 1e-3, 1e-2, 3e-2}) {
      spec.deflection_ratio = ratio;
      const CantileverResult c = run_cantilever(spec);
      lin.rows.push_back({sci(ratio, 0), sci((c.deflection / c.load) / (base.deflection / base.load) - 1.0), sci(c.even_part, 1)});
    }
  }
  R.set("CANT_LINEARITY_TABLE", lin.md());
  R.timings.push_back({"3. small-deflection cantilevers (all meshes)", since(t0)});
}

// ─────────────────────────────────────── 4. elastica ───────────────────────────────────────

void elastica_section(Report& R, const Options& o, const fs::path& img) {
  const auto t0 = Clock::now();
  // The elliptic-integral closed form (Bisshopp & Drucker 1945), evaluated once with mpmath at 30
  // digits, by the elliptic integrals and, independently, by quadrature of the first integral
  // (both agree to all digits given); docs/validation.md §4.
  struct Classic {
    double alpha, deflection, shortening;
  };
  const std::vector<Classic> table{{1, 0.3017207738, 0.0564332363},
                                   {2, 0.4934574804, 0.1606417208},
                                   {5, 0.7137915236, 0.3876283607},
                                   {10, 0.8106090249, 0.5549955978}};
  Table ref{{"α = PL²/(EI)", "θ'(0) L", "tip angle θ(L)", "x_tip / L", "y_tip / L", "√(2 sin θ_L / α) − x_tip/L",
             "−y/L, 1 − x/L (elliptic closed form)", "difference"}};
  double worst_table = 0;
  for (const auto& c : table) {
    const Elastica el = solve_elastica(c.alpha);
    worst_table = std::max({worst_table, std::abs(-el.tip_y - c.deflection), std::abs(1.0 - el.tip_x - c.shortening)});
    ref.rows.push_back({fmt("%g", c.alpha), fix(el.root_curvature, 8), fix(el.tip_angle, 8) + " (" + fix(el.tip_angle * 180 / std::numbers::pi, 3) + "°)",
                        fix(el.tip_x, 8), fix(el.tip_y, 8), sci(std::sqrt(2 * std::sin(el.tip_angle) / c.alpha) - el.tip_x),
                        fix(c.deflection, 10) + ", " + fix(c.shortening, 10),
                        sci(std::max(std::abs(-el.tip_y - c.deflection), std::abs(1.0 - el.tip_x - c.shortening)))});
  }
  R.set("ELASTICA_REF_TABLE", ref.md());
  // RK4 convergence of the reference itself.
  const Elastica e1 = solve_elastica(10.0, 1000), e2 = solve_elastica(10.0, 4000);
  R.set("ELASTICA_RK4", sci(std::hypot(e1.tip_x - e2.tip_x, e1.tip_y - e2.tip_y)));
  R.check("Elastica reference (shooting + RK4)", "elliptic-integral closed form (10 digits)",
          "max difference " + sci(worst_table), "1e-9", worst_table <= 1e-9);

  std::vector<double> alphas;
  for (double a = 0.5; a <= 10.0 + 1e-9; a += 0.5) alphas.push_back(a);
  struct RunSpec {
    double slender;
    int rows;
  };
  std::vector<RunSpec> runs{{10, 9}, {20, 5}, {20, 9}, {20, 17}}; // (10, 9): the unit test's mesh
  if (!o.quick) {
    runs.push_back({20, 33});
    runs.push_back({40, 17});
  }
  Table t{{"L/H", "rows × columns", "nodes", "α", "x/L FEM", "y/L FEM", "Δx/L", "Δy/L", "|Δ|/L", "Newton its (load steps)",
           "max strain at α = 10", "time"}};
  std::map<std::pair<double, int>, ElasticaRun> results;
  double test_error = 0;
  for (const auto& rs : runs) {
    ElasticaSpec spec;
    spec.slenderness = rs.slender;
    spec.rows = rs.rows;
    spec.alphas = alphas;
    const ElasticaRun run = run_elastica(spec);
    results[{rs.slender, rs.rows}] = run;
    bool first = true;
    for (const auto& p : run.points) {
      if (p.alpha != 1 && p.alpha != 2 && p.alpha != 5 && p.alpha != 10) continue;
      if (rs.slender == 10 && rs.rows == 9 && p.alpha == 2) test_error = p.error();
      t.rows.push_back({first ? fmt("%g", rs.slender) : "", first ? std::to_string(run.rows) + " × " + std::to_string(run.columns) : "",
                        first ? std::to_string(run.nodes) : "", fmt("%g", p.alpha), fix(p.tip_x, 5), fix(p.tip_y, 5),
                        sci(p.error_x()), sci(p.error_y()), sci(p.error()),
                        first ? std::to_string(run.newton_iterations) + " (" + std::to_string(run.load_steps) + ")" : "",
                        first ? pct(run.max_strain, 1) : "", first ? secs(run.seconds) : ""});
      first = false;
    }
    if (!run.converged) R.check("Elastica FEM L/H = " + fmt("%g", rs.slender), "", "did not converge", "", false);
  }
  R.set("ELASTICA_FEM_TABLE", t.md());
  R.check("Large-deflection cantilever α = 2, L/H = 10, 9 × 81 nodes", "elastica", "tip distance " + sci(test_error) + " L",
          "≤ 0.02 L (measured, discretization-dominated)", test_error <= 0.02);

  // Richardson per α from the three finest L/H = 20 meshes.
  const std::vector<int> fine = o.quick ? std::vector<int>{5, 9, 17} : std::vector<int>{9, 17, 33};
  Table ex{{"α", "x/L extrapolated", "y/L extrapolated", "Δx/L", "Δy/L", "observed order (y)"}};
  double worst_extrap = 0;
  for (double a : {1.0, 2.0, 5.0, 10.0}) {
    auto at = [&](int rows) {
      for (const auto& p : results[{20.0, rows}].points)
        if (p.alpha == a) return p;
      throw std::logic_error("alpha not recorded");
    };
    const auto p1 = at(fine[0]), p2 = at(fine[1]), p3 = at(fine[2]);
    const auto [xl, px] = richardson(p1.tip_x, p2.tip_x, p3.tip_x, 2.0);
    const auto [yl, py] = richardson(p1.tip_y, p2.tip_y, p3.tip_y, 2.0);
    (void)px;
    worst_extrap = std::max({worst_extrap, std::abs(xl - p3.reference.tip_x), std::abs(yl - p3.reference.tip_y)});
    ex.rows.push_back({fmt("%g", a), fix(xl, 5), fix(yl, 5), sci(xl - p3.reference.tip_x), sci(yl - p3.reference.tip_y), fix(py, 2)});
  }
  R.set("ELASTICA_EXTRAP_TABLE", ex.md());
  R.set("ELASTICA_EXTRAP_MESHES", std::to_string(fine[0]) + ", " + std::to_string(fine[1]) + " and " + std::to_string(fine[2]));
  R.check("Elastica, mesh-extrapolated FEM, L/H = 20, α ≤ 10", "elastica", "max |Δ| " + sci(worst_extrap) + " L",
          "≤ 0.01 L (shear, extensibility, material nonlinearity)", worst_extrap <= 0.01);

  // Plots: tip curves and shapes.
  Series ry{"−y_tip/L elastica"}, rx{"1 − x_tip/L elastica"};
  for (int i = 0; i <= 100; ++i) {
    const double a = 10.0 * i / 100.0;
    const Elastica el = solve_elastica(a, 1000);
    ry.x.push_back(a);
    ry.y.push_back(-el.tip_y);
    rx.x.push_back(a);
    rx.y.push_back(1.0 - el.tip_x);
  }
  ry.color = 0, rx.color = 1;
  std::vector<Series> tips{ry, rx};
  int color = 2;
  for (const auto& rs : runs) {
    if (rs.slender != 20 || rs.rows > 17) continue; // finer meshes are indistinguishable here
    const auto& run = results[{rs.slender, rs.rows}];
    Series fy{"FEM " + std::to_string(run.rows) + " × " + std::to_string(run.columns) + " (L/H = 20)"}, fx{""};
    for (const auto& p : run.points) {
      fy.x.push_back(p.alpha);
      fy.y.push_back(-p.tip_y);
      fx.x.push_back(p.alpha);
      fx.y.push_back(1.0 - p.tip_x);
    }
    fy.line = fx.line = false;
    fy.markers = fx.markers = true;
    fy.color = fx.color = color++;
    tips.push_back(fy);
    tips.push_back(fx);
  }
  PlotSpec pt{"Cantilever under a dead tip load: FEM vs elastica", "α = P L² / (E₂ I)", "tip deflection −y/L and shortening 1 − x/L"};
  pt.legend = LegendPosition::bottom_right;
  plot_xy(tips, pt, (img / "elastica_tip.png").string());

  std::vector<Series> shapes;
  const auto& finest = results[{20.0, fine[2]}];
  for (const auto& p : finest.points) {
    if (p.alpha != 1 && p.alpha != 2 && p.alpha != 5 && p.alpha != 10) continue;
    Series el{p.alpha == 1 ? "elastica" : ""}, fem{p.alpha == 1 ? "FEM middle row, " + std::to_string(finest.rows) + " × " + std::to_string(finest.columns) : ""};
    for (const auto& q : p.reference.shape) {
      el.x.push_back(q.x());
      el.y.push_back(q.y());
    }
    for (size_t i = 0; i < p.centerline.size(); i += std::max<size_t>(1, p.centerline.size() / 25)) {
      fem.x.push_back(p.centerline[i].x());
      fem.y.push_back(p.centerline[i].y());
    }
    fem.x.push_back(p.centerline.back().x());
    fem.y.push_back(p.centerline.back().y());
    el.color = 0;
    fem.color = 1;
    fem.line = false;
    fem.markers = true;
    shapes.push_back(el);
    shapes.push_back(fem);
  }
  PlotSpec sp{"Deformed centerlines at α = 1, 2, 5, 10 (L/H = 20)", "x / L", "y / L"};
  sp.equal_aspect = true;
  sp.legend = LegendPosition::bottom_left;
  sp.height = 620;
  plot_xy(shapes, sp, (img / "elastica_shapes.png").string());
  R.timings.push_back({"4. elastica (" + std::to_string(runs.size()) + " meshes × 20 load steps)", since(t0)});
}

// ─────────────────────────────────────── 5. dynamics ───────────────────────────────────────

void dynamics_section(Report& R, const fs::path& img) {
  const auto t0 = Clock::now();
  const std::vector<double> hs{0.02, 0.01, 0.005, 0.0025};
  Table f{{"h", "steps", "max ‖p_k − p_0‖/‖p_0‖", "max |ΔL_k − h Σ m v_k×v_{k−1}| / L_0", "(L_T − L_0)/L_0",
           "rigid estimate (1+2ω²hT)^(−1/2) − 1", "(E_T − E_0)/E_0", "max step increase of E / E_0", "time"}};
  std::vector<Series> ls;
  double worst_p = 0, worst_id = 0;
  std::vector<double> dL;
  bool conv = true;
  for (double h : hs) {
    const FreeBodyRun r = run_free_body(h, 2.0);
    conv = conv && r.converged;
    worst_p = std::max(worst_p, r.linear_momentum_error);
    worst_id = std::max(worst_id, r.identity_error);
    dL.push_back(r.angular_momentum_change);
    f.rows.push_back({fmt("%g", h), std::to_string(r.steps), sci(r.linear_momentum_error), sci(r.identity_error),
                      sci(r.angular_momentum_change, 3), sci(r.rigid_estimate, 3), sci(r.energy_change, 3),
                      sci(r.max_energy_increase), secs(r.seconds)});
    Series s{"h = " + fmt("%g", h), r.time, r.angular_momentum};
    ls.push_back(s);
  }
  R.set("FREE_TABLE", f.md());
  std::string orders;
  for (size_t i = 1; i < dL.size(); ++i) orders += (i > 1 ? ", " : "") + fix(std::log2(dL[i - 1] / dL[i]), 2);
  R.set("FREE_ORDERS", orders);
  R.check("Free body: linear momentum", "conserved exactly", "max rel. drift " + sci(worst_p), "1e-11", conv && worst_p <= 1e-11);
  R.check("Free body: angular momentum identity", "ΔL = h Σ m v_k × v_{k−1}", "max rel. residual " + sci(worst_id), "1e-11",
          conv && worst_id <= 1e-11);
  R.check("Free body: angular momentum decay", "first order in h", "orders " + orders, "0.8 … 1.2",
          std::abs(std::log2(dL[dL.size() - 2] / dL.back()) - 1.0) <= 0.2);
  PlotSpec pl{"Free spinning bar, implicit Euler: angular momentum", "time t", "L(t) / L(0) (about the center of mass)"};
  pl.legend = LegendPosition::bottom_left;
  plot_xy(ls, pl, (img / "free_body_angular_momentum.png").string());

  PendulumSpec ps;
  const double T = rigid_pendulum_period(ps.length, ps.height, ps.gravity);
  R.set("PENDULUM_PERIOD", fix(T, 4));
  R.set("PENDULUM_COEFF", fix(rigid_pendulum_dissipation(ps.length, ps.height, ps.gravity, T), 3));
  Table p{{"h", "steps", "loss at t = T_rigid", "order", "leading-order prediction h·C", "measured / predicted",
           "loss at t = 4", "max step increase", "time"}};
  std::vector<Series> es;
  std::vector<double> losses;
  bool pconv = true, monotone = true;
  for (double h : hs) {
    const PendulumRun r = run_pendulum(h, ps);
    pconv = pconv && r.converged;
    monotone = monotone && r.max_energy_increase <= 1e-12;
    losses.push_back(r.loss_at_period);
    const size_t k = losses.size() - 1;
    p.rows.push_back({fmt("%g", h), std::to_string(r.steps), pct(r.loss_at_period, 2),
                      k ? fix(std::log2(losses[k - 1] / losses[k]), 2) : "", pct(r.predicted_loss, 2),
                      fix(r.loss_at_period / r.predicted_loss, 3), pct(r.loss_at_end, 2), sci(r.max_energy_increase),
                      secs(r.seconds)});
    es.push_back(Series("h = " + fmt("%g", h), r.time, r.energy));
  }
  // Extrapolate loss/h to h → 0 (linear in h from the two smallest steps).
  const double c1 = losses[2] / hs[2], c2 = losses[3] / hs[3];
  const double c0 = c2 + (c2 - c1) * hs[3] / (hs[2] - hs[3]);
  R.set("PENDULUM_EXTRAP", fix(c0, 2));
  R.set("PENDULUM_TABLE", p.md());
  R.check("Pendulum: mechanical energy never increases", "implicit Euler dissipates", monotone ? "max step increase ≤ 1e-12" : "increase seen",
          "1e-12 of m g L/2", pconv && monotone);
  const double last_order = std::log2(losses[2] / losses[3]);
  R.check("Pendulum: energy loss per period", "first order in h, coefficient C", "last order " + fix(last_order, 2) +
          ", extrapolated loss/h " + fix(c0, 1) + " vs C = " + R.values["PENDULUM_COEFF"],
          "order 0.8 … 1.2, coefficient within 5 %", std::abs(last_order - 1.0) <= 0.2 && std::abs(c0 / std::stod(R.values["PENDULUM_COEFF"]) - 1.0) <= 0.05);
  PlotSpec pe{"Stiff bar pendulum released from horizontal: implicit Euler energy", "time t", "(E(t) − E(0)) / (m g L/2)"};
  pe.legend = LegendPosition::bottom_left;
  plot_xy(es, pe, (img / "pendulum_energy.png").string());
  R.timings.push_back({"5. dynamics (4 + 4 runs)", since(t0)});
}

std::string fill_template(std::string text, const std::map<std::string, std::string>& values) {
  std::string out;
  size_t pos = 0;
  for (;;) {
    const size_t a = text.find('@', pos);
    if (a == std::string::npos) break;
    const size_t b = text.find('@', a + 1);
    if (b == std::string::npos) break;
    const std::string key = text.substr(a + 1, b - a - 1);
    const bool is_key = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) { return std::isupper(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_'; });
    if (!is_key) {
      out += text.substr(pos, a + 1 - pos);
      pos = a + 1;
      continue;
    }
    const auto it = values.find(key);
    if (it == values.end()) throw std::runtime_error("template placeholder @" + key + "@ has no value");
    out += text.substr(pos, a - pos) + it->second;
    pos = b + 1;
  }
  return out + text.substr(pos);
}

} // namespace

int main(int argc, char** argv) {
  softmanip::keep_freed_memory();
  softmanip::use_application_solver_settings(1); // BLAS at 1 thread, CHOLMOD's regions serial (app_solver.hpp)
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") o.quick = true;
    else if (a == "--output-dir" && i + 1 < argc) o.output_dir = argv[++i];
    else if (a == "--template" && i + 1 < argc) o.template_file = argv[++i];
    else if (a == "--pictures-of" && i + 1 < argc) o.pictures_of = argv[++i];
    else if (a == "--help" || a == "-h") {
      std::cout << "usage: softmanip_validate [--quick] [--output-dir DIR] [--template FILE] [--pictures-of SECTION]\n"
                   "Runs the physics validation and writes DIR/validation.md and DIR/validation/*.png\n"
                   "(DIR defaults to " << o.output_dir.string() << ").\n"
                   "--pictures-of SECTION: run that section only (e.g. \"patch tests\") and write its pictures,\n"
                   "not the report.\n";
      return 0;
    } else {
      std::cerr << "softmanip_validate: unknown argument '" << a << "' (try --help)\n";
      return 2;
    }
  }
  try {
    std::ifstream in(o.template_file);
    if (!in) throw std::runtime_error("cannot read the template '" + o.template_file.string() + "'");
    std::stringstream tpl;
    tpl << in.rdbuf();
    const fs::path img = o.output_dir / "validation";
    fs::create_directories(img);

    Report R;
    const auto t0 = Clock::now();
    const std::vector<std::pair<const char*, std::function<void()>>> sections{
        {"patch tests", [&] { patch_section(R, o, img); }},
        {"uniaxial tension", [&] { uniaxial_section(R, img); }},
        {"small-deflection cantilevers", [&] { cantilever_section(R, o, img); }},
        {"elastica", [&] { elastica_section(R, o, img); }},
        {"dynamics", [&] { dynamics_section(R, img); }},
    };
    bool known = o.pictures_of.empty();
    for (const auto& [name, run] : sections) {
      if (!o.pictures_of.empty() && o.pictures_of != name) continue;
      known = true;
      std::cout << "running " << name << "..." << std::flush;
      const auto ts = Clock::now();
      run();
      std::cout << " " << fix(since(ts), 2) << " s\n";
    }
    const double total = since(t0);
    if (!known) throw std::runtime_error("unknown section '" + o.pictures_of + "' for --pictures-of");
    if (!o.pictures_of.empty()) {
      std::cout << "wrote the pictures of " << o.pictures_of << " in " << img.string() << " (no report)\n";
      return 0;
    }

    Table s{{"case", "reference", "measured", "tolerance", "status"}};
    int failures = 0;
    for (const auto& c : R.checks) {
      s.rows.push_back({c.what, c.reference, c.measured, c.tolerance, status(c.ok)});
      failures += !c.ok;
    }
    R.set("SUMMARY_TABLE", s.md());
    Table t{{"section", "wall time"}};
    for (const auto& [name, sec] : R.timings) t.rows.push_back({name, secs(sec)});
    t.rows.push_back({"**total**", "**" + secs(total) + "**"});
    R.set("TIMING_TABLE", t.md());
    R.set("MODE", o.quick ? "**quick mode (`--quick`): the finest meshes are skipped; do not commit this output.**"
                          : "full run (every case, every mesh)");
    R.set("TOTAL_TIME", secs(total));

    const std::string md = fill_template(tpl.str(), R.values);
    const fs::path out = o.output_dir / "validation.md";
    std::ofstream file(out);
    if (!(file << md)) throw std::runtime_error("cannot write '" + out.string() + "'");
    std::cout << "wrote " << out.string() << " and " << img.string() << "/*.png in " << fix(total, 1) << " s; "
              << R.checks.size() - failures << "/" << R.checks.size() << " checks pass\n";
    return failures ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "softmanip_validate: " << e.what() << "\n";
    return 1;
  }
}
