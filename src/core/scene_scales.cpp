// check_scene_scales and friends (scene.hpp): numbers that are each finite but combine into
// energies, forces, stiffnesses or coordinates a double cannot carry. Reported at the key the user
// wrote, before anything is solved, instead of surfacing later as an "inverted triangle" (an
// energy that overflowed to +inf) or a degenerate triangle the input never listed.

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/actuators/controls.hpp"
#include "softmanip/core/material_info.hpp"
#include "softmanip/core/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

namespace softmanip {

namespace {

const double kHigh = std::pow(10.0, kScaleLimitExponent);
const double kLow = std::pow(10.0, -kScaleLimitExponent);

std::string sci(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

/// One factor of a checked product: value^power, reported at `path` when it is the outlier.
struct Factor {
  std::string path, name;
  double value;
  double power = 1.0;
};

/// Throws InputError when Π |value|^power lies above kHigh (upper) or below kLow (!upper). The
/// product is formed in logarithms, since it may itself overflow. Factors of value 0 make the
/// product 0: nothing to check.
void check_product(const std::string& what, const std::vector<Factor>& factors, bool upper) {
  double log_product = 0.0;
  const Factor* outlier = nullptr;
  double outlier_log = -1.0;
  for (const Factor& f : factors) {
    if (!(std::abs(f.value) > 0.0)) return;
    const double l = f.power * std::log10(std::abs(f.value));
    log_product += l;
    if (std::abs(l) > outlier_log) outlier_log = std::abs(l), outlier = &f;
  }
  const bool bad = upper ? log_product > kScaleLimitExponent : log_product < -kScaleLimitExponent;
  if (!bad || !outlier) return;
  std::string text;
  for (const Factor& f : factors) {
    text += (text.empty() ? "" : " · ") + f.name;
    if (f.power == 2.0) text += "²";
    if (f.power == -2.0) text += "⁻²";
  }
  text += " = ";
  bool first = true;
  for (const Factor& f : factors) {
    text += (first ? "" : " · ") + sci(f.value);
    if (f.power == 2.0) text += "²";
    if (f.power == -2.0) text += "⁻²";
    first = false;
  }
  char product[48];
  std::snprintf(product, sizeof product, "1e%+.0f", std::floor(log_product));
  throw InputError(outlier->path, what + " " + text + " ≈ " + product + " is " +
                                      (upper ? "above 1e+150" : "below 1e-150") + " (" + outlier->name + " = " +
                                      sci(outlier->value) +
                                      "); softmanip keeps energies, forces and stiffnesses within 1e±150 so that "
                                      "their squares are doubles");
}

/// Sizes of the rest mesh that the checks combine.
struct Geometry {
  double max_coordinate = 0.0; ///< M = max |X|
  double diagonal = 0.0;       ///< D
  double total_area = 0.0, min_area = 0.0;
  double min_edge = 0.0;       ///< ℓ
  int min_edge_triangle = 0;
  std::string position_path, extent_path, area_path; ///< where M, D and the areas are reported
};

double ulp(double m) { return std::nextafter(m, std::numeric_limits<double>::infinity()) - m; }

std::string bar_key(const std::string& key) { return "/mesh/bar/" + key; }

/// The mesh's sizes, after checking that coordinates and extents can be squared and that the
/// coordinates resolve the mesh. A bar (scene.bar) is checked from its spec, so that the problem
/// is named by the key that caused it, before any triangle of it is judged degenerate.
Geometry mesh_geometry(const Scene& s) {
  Geometry g;
  const Mesh& mesh = s.mesh;
  const int n = mesh.num_nodes();
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d X = node(mesh.rest, i);
    if (!X.allFinite()) return g; // validate_mesh names the vertex (total_area 0: no checks)
    lo = lo.cwiseMin(X);
    hi = hi.cwiseMax(X);
    g.max_coordinate = std::max(g.max_coordinate, X.cwiseAbs().maxCoeff());
  }
  if (n == 0) return g;
  const Eigen::Vector2d extent = hi - lo;
  g.diagonal = std::hypot(extent.x(), extent.y());
  const BarSpec* bar = s.bar && s.bar->columns * static_cast<long long>(s.bar->rows) == n ? &*s.bar : nullptr;
  const bool origin_dominates = bar && bar->origin.cwiseAbs().maxCoeff() >= std::max(bar->length, bar->height);
  const std::string longer = bar ? bar_key(bar->length >= bar->height ? "length" : "height") : "/mesh/vertices";
  g.position_path = bar ? (origin_dominates ? bar_key("origin") : longer) : "/mesh/vertices";
  g.extent_path = longer;
  g.area_path = longer;

  if (g.max_coordinate > kHigh)
    throw InputError(g.position_path, "coordinates reach " + sci(g.max_coordinate) +
                                          ", beyond 1e+150: their squares (distances, areas, energies) "
                                          "overflow doubles; use a smaller length unit or move the body");
  if (g.diagonal > kHigh)
    throw InputError(g.extent_path, "the body spans " + sci(extent.x()) + " × " + sci(extent.y()) +
                                        ", beyond 1e+150: its squared size overflows doubles; use a larger "
                                        "length unit");

  if (bar) {
    // The bar's cells, from its spec (make_bar's spacing).
    const double dx = bar->length / (bar->columns - 1), dy = bar->height / (bar->rows - 1);
    const std::string cells = "cells of " + sci(dx) + " × " + sci(dy);
    const double spacing = ulp(g.max_coordinate);
    const std::string thin = bar_key(dx <= dy ? "length" : "height");
    if (!(std::min(dx, dy) >= kMinResolution * spacing)) {
      // The coordinates are large because of the origin or of the bar's longer side.
      throw InputError(g.position_path, "the bar's " + cells + " are not resolved by doubles at coordinates up to " +
                                            sci(g.max_coordinate) + " (spacing of doubles there " + sci(spacing) +
                                            "; a cell must span at least 1e4 of them): " +
                                            (origin_dominates ? "move the origin closer to (0, 0)"
                                                              : "shorten the bar or use fewer, larger cells"));
    }
    if (std::min(dx, dy) < kLow)
      throw InputError(thin, "the bar's " + cells + " are below 1e-150: their squares underflow");
    // validate_mesh's degeneracy test, A_t > 1e-14·D², on the bar's triangles of area dx·dy/2.
    if (!(0.5 * dx * dy > 1e-14 * g.diagonal * g.diagonal))
      throw InputError(thin, "the bar's " + cells + " are too thin for its size " + sci(bar->length) + " × " +
                                 sci(bar->height) + " (triangle area " + sci(0.5 * dx * dy) +
                                 " at most 1e-14 · diagonal²): change the length, height, columns or rows");
  }

  g.min_area = std::numeric_limits<double>::infinity();
  g.min_edge = std::numeric_limits<double>::infinity();
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k)
      if (tri[k] < 0 || tri[k] >= n) {
        g.total_area = 0.0; // validate_mesh names the index; nothing is checked here
        return g;
      }
    const double a = signed_area(mesh.rest, tri);
    g.total_area += std::abs(a);
    g.min_area = std::min(g.min_area, std::abs(a));
    for (int k = 0; k < 3; ++k) {
      const double e = (node(mesh.rest, tri[(k + 1) % 3]) - node(mesh.rest, tri[k])).norm();
      if (e < g.min_edge) g.min_edge = e, g.min_edge_triangle = static_cast<int>(t);
    }
  }
  if (mesh.triangles.empty()) g.min_area = g.min_edge = 0.0;
  // An explicit mesh whose shortest edge is not resolved: its triangles would be degenerate after
  // rounding (validate_mesh then names the triangle; this names the coordinates as the cause).
  if (!bar && g.min_edge > 0.0 && g.min_edge < kMinResolution * ulp(g.max_coordinate))
    throw InputError("/mesh/vertices", "coordinates reach " + sci(g.max_coordinate) +
                                           " where doubles are spaced " + sci(ulp(g.max_coordinate)) +
                                           ", but the shortest edge (triangle " +
                                           std::to_string(g.min_edge_triangle) + ") is " + sci(g.min_edge) +
                                           ": an edge must span at least 1e4 of that spacing; move the body "
                                           "closer to the origin");
  return g;
}


void check_timestep(const Scene& s, const Geometry& g, double h, const std::string& where) {
  if (!(h >= kLow))
    throw InputError(where, "time step h = " + sci(h) +
                                " is below 1e-150: h² underflows, and the inertia term m/h² of implicit Euler "
                                "overflows");
  check_product("the inertia scale", {{"/density", "ρ", s.density}, {g.area_path, "A", g.total_area},
                                      {g.extent_path, "D", g.diagonal, 2.0}, {where, "h", h, -2.0}},
                true);
}

int pin_count(const Scene& s) {
  int pins = 0;
  for (const Handle& h : s.handles) pins += static_cast<int>(h.nodes.size());
  return pins;
}

void check_controls(const Scene& s, const Geometry& g, const Eigen::VectorXd& u, const std::string& where) {
  const ControlLayout layout = make_control_layout(s);
  if (u.size() != layout.size()) return; // validate_scene reports the length
  // The kind owning each actuator control (nullptr for the handles').
  std::vector<const ActuatorKind*> owner(static_cast<size_t>(layout.size()), nullptr);
  for (size_t a = 0; a < layout.actuators.size(); ++a)
    for (int k : layout.actuators[a]) owner[static_cast<size_t>(k)] = s.actuators[a].kind();
  const bool option = where.empty() || where[0] != '/';
  const double size = std::max(g.max_coordinate, g.diagonal);
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    if (!std::isfinite(u[k])) continue; // validate_scene / the option parser report it
    const ControlSpec& spec = layout.specs[static_cast<size_t>(k)];
    const std::string path = option ? where : where + "/" + std::to_string(k);
    const std::string entry = option ? "entry " + std::to_string(k) + " (" + spec.name + ") = " + sci(u[k]) + ": "
                                     : spec.name + " = " + sci(u[k]) + ": ";
    const double v = std::abs(u[k]);
    if (spec.group == ControlGroup::translation) {
      const double reach = g.max_coordinate + v;
      if (g.min_edge > 0.0 && !(g.min_edge >= kMinResolution * ulp(reach)))
        throw InputError(path, entry + "the handle would carry its nodes to coordinates near " + sci(reach) +
                                   ", where doubles are spaced " + sci(ulp(reach)) + ", too coarse for the mesh's " +
                                   "shortest edge " + sci(g.min_edge) + " (it must span at least 1e4 of them)");
      if (s.pin_mode == PinMode::penalty)
        check_product(entry + "the pin energy", {{"/pin_stiffness", "k", s.pin_stiffness}, {path, "t", v, 2.0},
                                                 {"/handles", "pins", static_cast<double>(pin_count(s))}},
                      true);
    } else if (const ActuatorKind* kind = owner[static_cast<size_t>(k)]) {
      // The control's work over the body: times its extent (a cable's tension) or area (a pressure).
      if (kind->work_scale == ControlWorkScale::extent)
        check_product(entry + kind->work_name, {{path, kind->work_symbol, v}, {g.extent_path, "D", size}}, true);
      else
        check_product(entry + kind->work_name, {{path, kind->work_symbol, v}, {g.area_path, "A", g.total_area}}, true);
    }
  }
}

} // namespace

namespace detail {

/// The geometry checks of check_scene_scales alone (the mesh and, for a bar, its spec).
void check_mesh_scales(const Scene& s) { mesh_geometry(s); }

/// check_scene_scales with the key of the moduli the user wrote ("/material/youngs_modulus" when
/// the scene gave E and ν; empty: "/material/mu" or "/material/kappa"). Called by scene_from_json
/// before validate_mesh, so that a bar's geometry is reported at its keys.
void check_scene_scales(const Scene& s, const std::string& material_key) {
  const Geometry g = mesh_geometry(s);
  if (g.total_area == 0.0) return; // validate_mesh reports the mesh
  // Every material (the body's and each region's): each declared parameter within 1e±150, and the
  // elastic energy and stiffness scales (μ + λ, the small-strain Lamé constants) times the areas.
  auto check_material = [&](const Material& mat, const std::string& path, const std::string& key) {
    const MaterialModelInfo* info = mat.info();
    if (!info || mat.values.size() != info->parameters.size()) return; // validate_scene reports it
    double largest = 0.0;
    std::string largest_path = path + "/" + info->parameters[0].name;
    for (std::size_t i = 0; i < mat.values.size(); ++i) {
      const MaterialParameter& p = info->parameters[i];
      const double value = mat.values[i];
      if (!p.accepts(value)) return; // validate_scene reports it
      const std::string name = p.name == std::string("mu") ? "μ" : p.name == std::string("kappa") ? "κ" : p.name;
      if (value != 0.0 && (std::abs(value) > kHigh || std::abs(value) < kLow))
        throw InputError(key.empty() ? path + "/" + p.name : key,
                         name + " = " + sci(value) +
                             " lies outside 1e±150: the elastic forces and stiffnesses would overflow or underflow");
      if (std::abs(value) > largest) largest = std::abs(value), largest_path = path + "/" + p.name;
    }
    const LameParameters lame = info->small_strain(mat.values);
    const std::string moduli = key.empty() ? largest_path : key;
    check_product("the elastic energy scale",
                  {{moduli, "(μ + λ)", lame.mu + lame.lambda}, {g.area_path, "A", g.total_area}}, true);
    check_product("the smallest triangle's stiffness",
                  {{moduli, "(μ + λ)", lame.mu + lame.lambda}, {g.area_path, "A_min", g.min_area}}, false);
  };
  check_material(s.material, "/material", material_key);
  for (std::size_t r = 0; r < s.regions.size(); ++r)
    check_material(s.regions[r].material, "/materials/" + std::to_string(r), "");
  if (!(s.density > 0.0 && std::isfinite(s.density))) return; // validate_scene reports it
  check_product("the mass", {{"/density", "ρ", s.density}, {g.area_path, "A", g.total_area}}, true);
  check_product("the smallest triangle's mass", {{"/density", "ρ", s.density}, {g.area_path, "A_min", g.min_area}},
                false);
  const double size = std::max(g.max_coordinate, g.diagonal);
  if (s.gravity.allFinite())
    check_product("the gravity energy", {{"/density", "ρ", s.density}, {g.area_path, "A", g.total_area},
                                         {"/gravity", "|g|", std::hypot(s.gravity.x(), s.gravity.y())}, {g.position_path, "size", size}},
                  true);
  if (s.pin_mode == PinMode::penalty && s.pin_stiffness > 0.0 && std::isfinite(s.pin_stiffness))
    check_product("the pin energy of a displacement the body's size",
                  {{"/pin_stiffness", "k", s.pin_stiffness}, {g.extent_path, "D", g.diagonal, 2.0},
                   {"/handles", "pins", static_cast<double>(pin_count(s))}},
                  true);
  for (size_t l = 0; l < s.loads.size(); ++l)
    if (s.loads[l].force.allFinite())
      check_product("the load's work", {{"/loads/" + std::to_string(l) + "/force", "|f|", std::hypot(s.loads[l].force.x(), s.loads[l].force.y())},
                                        {g.position_path, "size", size}},
                    true);
  if (s.timestep > 0.0 && std::isfinite(s.timestep)) check_timestep(s, g, s.timestep, "/timestep");
  check_controls(s, g, s.control, "/control");
}

} // namespace detail

void check_scene_scales(const Scene& scene) { detail::check_scene_scales(scene, ""); }

void check_timestep_scales(const Scene& scene, double h, const std::string& where) {
  const Geometry g = mesh_geometry(scene);
  if (g.total_area > 0.0 && scene.density > 0.0) check_timestep(scene, g, h, where);
}

void check_control_scales(const Scene& scene, const Eigen::VectorXd& u, const std::string& where) {
  check_controls(scene, mesh_geometry(scene), u, where);
}

} // namespace softmanip
