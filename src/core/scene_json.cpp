// The JSON scene format (docs/scene-format.md): parsing with precise error paths, and writing back.
//
// Every reader below takes the JSON value and its JSON pointer, and throws InputError(pointer, …)
// on the first problem, so that a user sees exactly which entry of which list is wrong.

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/actuators/controls.hpp"
#include "softmanip/ik/ik_settings.hpp"
#include "softmanip/core/material_info.hpp"
#include "softmanip/io/mesh_io.hpp"
#include "softmanip/core/scene.hpp"

#include "core/json_tree.hpp"
#include "core/scene_parse.hpp"

#include <Eigen/LU> // Matrix2d::inverse(); without it Eigen recurses forever at run time
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <initializer_list>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace softmanip {

// ---------------------------------------------------------------------------------------------
// Names of the IK settings (declared in ik_settings.hpp).

namespace {
constexpr std::pair<IkMethod, const char*> kMethodNames[] = {
    {IkMethod::gauss_newton, "gauss-newton"},
    {IkMethod::gradient_descent, "gradient-descent"},
    {IkMethod::lbfgs, "lbfgs"},
};
constexpr std::pair<GradientPath, const char*> kGradientNames[] = {
    {GradientPath::fd_objective, "fd-objective"},   {GradientPath::fd_pieces, "fd-pieces"},
    {GradientPath::analytic_dOdx, "analytic-dOdx"}, {GradientPath::solve_dxdu, "solve-dxdu"},
    {GradientPath::analytic, "analytic"},           {GradientPath::adjoint, "adjoint"},
};
constexpr std::pair<RegularizerKind, const char*> kRegularizerNames[] = {
    {RegularizerKind::rigidity, "rigidity"},
    {RegularizerKind::elastic, "elastic"},
};

constexpr std::pair<PinMode, const char*> kPinModeNames[] = {
    {PinMode::penalty, "penalty"},
    {PinMode::exact, "exact"},
};

template <class Enum, size_t N> const char* name_of(const std::pair<Enum, const char*> (&table)[N], Enum e) {
  for (const auto& [value, name] : table)
    if (value == e) return name;
  return "?";
}

template <class Enum, size_t N>
bool value_of(const std::pair<Enum, const char*> (&table)[N], const std::string& s, Enum& e) {
  for (const auto& [value, name] : table)
    if (s == name) {
      e = value;
      return true;
    }
  return false;
}

template <class Enum, size_t N> std::string name_list(const std::pair<Enum, const char*> (&table)[N]) {
  std::string list;
  for (const auto& entry : table)
    list += (list.empty() ? "" : ", ") + std::string(entry.second);
  return list;
}
} // namespace

const char* to_string(IkMethod m) { return name_of(kMethodNames, m); }
const char* to_string(PinMode m) { return name_of(kPinModeNames, m); }
bool from_string(const std::string& s, PinMode& m) { return value_of(kPinModeNames, s, m); }
const char* to_string(GradientPath p) { return name_of(kGradientNames, p); }
const char* to_string(RegularizerKind k) { return name_of(kRegularizerNames, k); }
bool from_string(const std::string& s, IkMethod& m) { return value_of(kMethodNames, s, m); }
bool from_string(const std::string& s, GradientPath& p) { return value_of(kGradientNames, s, p); }
bool from_string(const std::string& s, RegularizerKind& k) { return value_of(kRegularizerNames, s, k); }

// Shared with scene.cpp (defined there).
namespace detail {
std::vector<Feature> default_bar_features(const BarSpec& bar);
std::vector<Handle> default_bar_handles(const BarSpec& bar, const Mesh& mesh);
void validate_mesh(const Mesh& mesh);
void check_mesh_scales(const Scene& s);                                 // scene_scales.cpp
void check_scene_scales(const Scene& s, const std::string& material_key); // scene_scales.cpp
} // namespace detail

namespace scene_parse {

using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;

// ---------------------------------------------------------------------------------------------
// Paths and messages.

/// Escapes a key for use in a JSON pointer (RFC 6901: '~' → "~0", '/' → "~1"); a key too long
/// for a message is cut (detail::json_excerpt: the known keys are short, so only an unknown one is).
std::string escape_key(const std::string& key) { return detail::json_excerpt(detail::json_pointer_key(key)); }

/// A value of the user's (a name, a key) quoted for a message, cut to about 80 bytes.
std::string quote_value(const std::string& text) {
  std::string out = "'"; // appended: GCC 12 flags "'" + std::string (an insert) with a false -Wrestrict
  out += detail::json_excerpt(text);
  out += "'";
  return out;
}

std::string child(const std::string& path, const std::string& key) { return path + "/" + escape_key(key); }
std::string child(const std::string& path, size_t index) { return path + "/" + std::to_string(index); }

/// Shortest round-trip text of a number, as a user would write it ("2", "0.1", "1e-06", "inf").
std::string number_text(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  std::string text = json(v).dump();
  if (text.size() > 2 && text.compare(text.size() - 2, 2, ".0") == 0) text.resize(text.size() - 2);
  return text;
}

std::string point_text(const Eigen::Vector2d& p) {
  // Appended piecewise: GCC 12 flags "(" + … with a false -Wrestrict.
  std::string text = "(";
  text += number_text(p.x());
  text += ", ";
  text += number_text(p.y());
  text += ")";
  return text;
}

std::string type_name(const json& j) { return j.type_name(); }

[[noreturn]] void wrong_type(const json& j, const std::string& path, const std::string& expected) {
  throw InputError(path, "expected " + expected + ", got " + type_name(j));
}

using KeyList = std::initializer_list<const char*>;

/// "unknown key 'desnity'; did you mean 'density'?" or, with no close match, the allowed keys.
std::string unknown_key_message(const std::string& key, const std::vector<std::string>& allowed) {
  const std::string best = closest_name(key, allowed);
  // A key too long to repeat is shown cut in the path already.
  std::string message =
      key.size() > 80 ? "unknown key of " + std::to_string(key.size()) + " bytes" : "unknown key " + quote_value(key);
  if (!best.empty()) return message + "; did you mean '" + best + "'?";
  std::string list;
  for (const std::string& k : allowed)
    list += (list.empty() ? "" : ", ") + k;
  return message + "; expected one of: " + list;
}

// ---------------------------------------------------------------------------------------------
// Typed access. Each checks the JSON type and range and names the path on failure.

void expect_object(const json& j, const std::string& path) {
  if (!j.is_object()) wrong_type(j, path, "an object");
}

void expect_array(const json& j, const std::string& path) {
  if (!j.is_array()) wrong_type(j, path, "an array");
}

/// Rejects keys outside `allowed`: a typo must not silently fall back to a default.
void check_keys(const json& obj, const std::string& path, const std::vector<std::string>& allowed) {
  for (const auto& item : obj.items()) {
    const std::string& key = item.key(); // not a structured binding: clang 14 cannot capture those
    const bool known = std::any_of(allowed.begin(), allowed.end(), [&](const std::string& k) { return key == k; });
    if (!known) throw InputError(child(path, key), unknown_key_message(key, allowed));
  }
}

void check_keys(const json& obj, const std::string& path, KeyList allowed) {
  check_keys(obj, path, std::vector<std::string>(allowed.begin(), allowed.end()));
}

/// The member `key` of an object, or nullptr when absent.
const json* member(const json& obj, const char* key) {
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

const json& required_member(const json& obj, const std::string& path, const char* key, const std::string& why) {
  const json* j = member(obj, key);
  if (!j) throw InputError(child(path, key), "missing" + (why.empty() ? std::string() : " (" + why + ")"));
  return *j;
}

double read_number(const json& j, const std::string& path) {
  if (!j.is_number()) wrong_type(j, path, "a number");
  const double v = j.get<double>();
  // JSON has no NaN/inf literals, but an overflowing literal such as 1e400 parses to inf.
  if (!std::isfinite(v)) throw InputError(path, "number is not finite (" + number_text(v) + ")");
  return v;
}

double read_positive(const json& j, const std::string& path) {
  const double v = read_number(j, path);
  if (!(v > 0)) throw InputError(path, "must be positive, got " + number_text(v));
  return v;
}

/// An integer that fits in int. Integral floats ("3.0", as some writers emit) are accepted.
int read_int(const json& j, const std::string& path) {
  constexpr double lo = std::numeric_limits<int>::min(), hi = std::numeric_limits<int>::max();
  const auto out_of_range = [&] { return InputError(path, "integer " + j.dump() + " is out of range"); };
  if (j.is_number_unsigned()) {
    if (j.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)) throw out_of_range();
    return static_cast<int>(j.get<std::uint64_t>());
  }
  if (j.is_number_integer()) {
    const std::int64_t v = j.get<std::int64_t>();
    if (v < lo || v > hi) throw out_of_range();
    return static_cast<int>(v);
  }
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (!std::isfinite(v) || v != std::floor(v)) throw InputError(path, "expected an integer, got " + number_text(v));
    if (v < lo || v > hi) throw out_of_range();
    return static_cast<int>(v);
  }
  wrong_type(j, path, "an integer");
}

int read_node(const json& j, const std::string& path, int num_nodes) {
  const int i = read_int(j, path);
  if (i < 0 || i >= num_nodes)
    throw InputError(path, "node index " + std::to_string(i) + " out of range [0, " + std::to_string(num_nodes) + ")");
  return i;
}

std::string read_string(const json& j, const std::string& path) {
  if (!j.is_string()) wrong_type(j, path, "a string");
  return j.get<std::string>();
}

/// An array of exactly n elements.
void expect_array_of(const json& j, const std::string& path, size_t n, const std::string& what) {
  if (!j.is_array()) wrong_type(j, path, what);
  if (j.size() != n) throw InputError(path, "expected " + what + ", got an array of " + std::to_string(j.size()));
}

Eigen::Vector2d read_vec2(const json& j, const std::string& path) {
  expect_array_of(j, path, 2, "[x, y] (an array of 2 numbers)");
  return {read_number(j[0], child(path, 0)), read_number(j[1], child(path, 1))};
}

std::vector<Eigen::Vector2d> read_vec2_list(const json& j, const std::string& path) {
  expect_array(j, path);
  std::vector<Eigen::Vector2d> out;
  for (size_t k = 0; k < j.size(); ++k)
    out.push_back(read_vec2(j[k], child(path, k)));
  return out;
}

// ---------------------------------------------------------------------------------------------
// "mesh"

std::vector<int> read_node_list(const json& j, const std::string& path, int num_nodes);

/// The mesh and, when it came from "bar", its spec (which drives the default handles/features);
/// its groups, the Gmsh file it was read from, and notes about the reading.
struct MeshSource {
  Mesh mesh;
  std::optional<BarSpec> bar;
  std::vector<MeshGroup> groups;
  std::string file;
  std::vector<std::string> warnings;
};

BarSpec read_bar(const json& j, const std::string& path) {
  expect_object(j, path);
  check_keys(j, path, {"length", "height", "columns", "rows", "origin"});
  BarSpec bar; // missing fields keep the default bar's values
  if (const json* v = member(j, "length")) bar.length = read_positive(*v, child(path, "length"));
  if (const json* v = member(j, "height")) bar.height = read_positive(*v, child(path, "height"));
  for (const char* key : {"columns", "rows"})
    if (const json* v = member(j, key)) {
      // A count beyond what a bar may hold at all (1e150 columns) is "too many nodes", not an int
      // range problem.
      if (v->is_number() && v->get<double>() > static_cast<double>(kMaxBarNodes))
        throw InputError(child(path, key), "too many nodes: " + std::string(key) + " = " + number_text(v->get<double>()) +
                                               ", but a bar has at most " + std::to_string(kMaxBarNodes) +
                                               " nodes (columns · rows)");
      const int n = read_int(*v, child(path, key));
      if (n < 2) throw InputError(child(path, key), "must be at least 2 (it counts nodes), got " + std::to_string(n));
      (std::string(key) == "columns" ? bar.columns : bar.rows) = n;
    }
  if (const json* v = member(j, "origin")) bar.origin = read_vec2(*v, child(path, "origin"));
  // Guards against int overflow and absurd allocations from a typo such as 30000000 columns: the
  // counts in 64 bits, reported at the larger of the two keys.
  const long long nodes = static_cast<long long>(bar.columns) * bar.rows;
  if (nodes > kMaxBarNodes) {
    const long long triangles = 2LL * (bar.columns - 1) * (bar.rows - 1);
    throw InputError(child(path, bar.columns >= bar.rows ? "columns" : "rows"),
                     "too many nodes: a " + std::to_string(bar.columns) + " × " + std::to_string(bar.rows) + " bar has " +
                         std::to_string(nodes) + " nodes and " + std::to_string(triangles) +
                         " triangles; at most " + std::to_string(kMaxBarNodes) + " nodes are allowed");
  }
  return bar;
}

Mesh read_explicit_mesh(const json& j, const std::string& path) {
  const std::string vpath = child(path, "vertices"), tpath = child(path, "triangles");
  const json& vertices = required_member(j, path, "vertices", "required with 'triangles'");
  const json& triangles = required_member(j, path, "triangles", "required with 'vertices'");
  const std::vector<Eigen::Vector2d> points = read_vec2_list(vertices, vpath);
  Mesh mesh;
  mesh.rest.resize(2 * static_cast<Eigen::Index>(points.size()));
  for (size_t i = 0; i < points.size(); ++i)
    node(mesh.rest, static_cast<int>(i)) = points[i];
  expect_array(triangles, tpath);
  for (size_t t = 0; t < triangles.size(); ++t) {
    const std::string p = child(tpath, t);
    expect_array_of(triangles[t], p, 3, "[a, b, c] (an array of 3 node indices)");
    std::array<int, 3> tri;
    for (size_t k = 0; k < 3; ++k)
      tri[k] = read_node(triangles[t][k], child(p, k), mesh.num_nodes());
    mesh.triangles.push_back(tri);
  }
  return mesh;
}

/// An explicit mesh's "groups": [{"name", "tag"?, exactly one of "points" | "edges" | "triangles"}].
std::vector<MeshGroup> read_groups(const json& j, const std::string& path, const Mesh& mesh) {
  expect_array(j, path);
  std::vector<MeshGroup> groups;
  for (size_t g = 0; g < j.size(); ++g) {
    const std::string p = child(path, g);
    expect_object(j[g], p);
    check_keys(j[g], p, {"name", "tag", "points", "edges", "triangles"});
    MeshGroup group;
    group.name = read_string(required_member(j[g], p, "name"), child(p, "name"));
    if (group.name.empty()) throw InputError(child(p, "name"), "a group needs a non-empty name");
    if (const json* v = member(j[g], "tag")) {
      group.tag = read_int(*v, child(p, "tag"));
      if (group.tag <= 0) throw InputError(child(p, "tag"), "must be positive, got " + std::to_string(group.tag));
    }
    const int forms = int(j[g].contains("points")) + int(j[g].contains("edges")) + int(j[g].contains("triangles"));
    if (forms != 1) throw InputError(p, "give exactly one of 'points', 'edges' or 'triangles'");
    if (const json* v = member(j[g], "points")) {
      group.dim = 0;
      group.points = read_node_list(*v, child(p, "points"), mesh.num_nodes());
    } else if (const json* v = member(j[g], "edges")) {
      group.dim = 1;
      const std::string e = child(p, "edges");
      expect_array(*v, e);
      for (size_t k = 0; k < v->size(); ++k) {
        expect_array_of((*v)[k], child(e, k), 2, "[a, b] (an array of 2 node indices)");
        group.edges.push_back({read_node((*v)[k][0], child(child(e, k), 0), mesh.num_nodes()),
                               read_node((*v)[k][1], child(child(e, k), 1), mesh.num_nodes())});
      }
    } else {
      group.dim = 2;
      const json& t = j[g]["triangles"];
      const std::string tp = child(p, "triangles");
      expect_array(t, tp);
      for (size_t k = 0; k < t.size(); ++k) {
        const int i = read_int(t[k], child(tp, k));
        if (i < 0 || i >= mesh.num_triangles())
          throw InputError(child(tp, k), "triangle index " + std::to_string(i) + " out of range [0, " +
                                             std::to_string(mesh.num_triangles()) + ")");
        group.triangles.push_back(i);
      }
    }
    const size_t count = group.points.size() + group.edges.size() + group.triangles.size();
    if (count == 0) throw InputError(p, "group " + quote_value(group.name) + " is empty");
    groups.push_back(std::move(group));
  }
  return groups;
}

/// Notes about a mesh Gmsh read or generated, for Scene::warnings.
void note_import(const ImportedMesh& m, const std::string& source, std::vector<std::string>& warnings) {
  if (m.ignored_elements > 0)
    warnings.push_back(source + ": ignored " + std::to_string(m.ignored_elements) +
                       " elements that are not linear triangles, lines or points (" + m.ignored_summary + ")");
  if (m.reoriented > 0)
    warnings.push_back(source + ": reoriented " + std::to_string(m.reoriented) +
                       " clockwise triangles to counter-clockwise");
}

/// "file": a Gmsh .msh file, relative to the scene's folder. Its problems are reported at
/// /mesh/file, naming the file.
void read_mesh_file(const json& j, const std::string& path, const std::string& base_dir, MeshSource& source) {
  const std::string fpath = child(path, "file");
  const std::string name = read_string(j, fpath);
  if (name.empty()) throw InputError(fpath, "empty file name");
  const std::filesystem::path p(name);
  source.file = p.is_absolute() || base_dir.empty() ? name : (std::filesystem::path(base_dir) / p).string();
  ImportedMesh m;
  try {
    m = read_gmsh_file(source.file);
  } catch (const InputError& e) {
    throw InputError(fpath, e.what()); // "<file>: <problem>"
  }
  note_import(m, source.file, source.warnings);
  source.mesh = std::move(m.mesh);
  source.groups = std::move(m.groups);
}

/// "outline" (+ "holes", "size"): a polygon meshed by Gmsh.
void read_outline(const json& j, const std::string& path, MeshSource& source) {
  Outline o;
  o.outline = read_vec2_list(required_member(j, path, "outline"), child(path, "outline"));
  if (const json* v = member(j, "holes")) {
    const std::string hpath = child(path, "holes");
    expect_array(*v, hpath);
    for (size_t k = 0; k < v->size(); ++k) o.holes.push_back(read_vec2_list((*v)[k], child(hpath, k)));
  }
  o.size = read_positive(required_member(j, path, "size", "the target edge length of the outline's mesh"),
                         child(path, "size"));
  ImportedMesh m = mesh_outline(o, path);
  note_import(m, "the outline's mesh", source.warnings);
  source.mesh = std::move(m.mesh);
  source.groups = std::move(m.groups);
}

MeshSource read_mesh(const json& j, const std::string& path, const std::string& base_dir) {
  expect_object(j, path);
  check_keys(j, path, {"bar", "vertices", "triangles", "groups", "file", "outline", "holes", "size"});
  const bool has_bar = j.contains("bar"), has_explicit = j.contains("vertices") || j.contains("triangles");
  const bool has_file = j.contains("file"), has_outline = j.contains("outline");
  const int forms = int(has_bar) + int(has_explicit) + int(has_file) + int(has_outline);
  if (forms > 1)
    throw InputError(path, "give one of 'bar', 'vertices' and 'triangles', 'file' or 'outline', not several");
  if (forms == 0) {
    const char* stray = j.contains("groups") ? "groups" : j.contains("holes") ? "holes" : j.contains("size") ? "size" : nullptr;
    if (stray) throw InputError(child(path, stray), std::string("'") + stray + "' needs " +
                                                        (std::string(stray) == "groups" ? "'vertices' and 'triangles'" : "'outline'"));
    throw InputError(path, "expected 'bar', 'vertices' and 'triangles', 'file' or 'outline'");
  }
  for (const char* key : {"holes", "size"})
    if (j.contains(key) && !has_outline) throw InputError(child(path, key), std::string("'") + key + "' belongs to 'outline'");
  if (j.contains("groups") && !has_explicit)
    throw InputError(child(path, "groups"), "'groups' belongs to an explicit mesh ('vertices' and 'triangles'); "
                                            "a file or an outline brings its own");
  MeshSource source;
  if (has_bar) {
    source.bar = read_bar(j["bar"], child(path, "bar"));
    source.mesh = make_bar(*source.bar);
  } else if (has_file) {
    read_mesh_file(j["file"], path, base_dir, source);
  } else if (has_outline) {
    read_outline(j, path, source);
  } else {
    source.mesh = read_explicit_mesh(j, path);
    if (const json* v = member(j, "groups")) source.groups = read_groups(*v, child(path, "groups"), source.mesh);
  }
  return source;
}

// ---------------------------------------------------------------------------------------------
// "material"

/// A registered material model name (softmanip/energy/material.hpp); an unknown one is an error that
/// suggests a close name and lists the registered ones.
std::string read_material_model(const json& j, const std::string& path) {
  const std::string name = read_string(j, path);
  if (find_material_model(name)) return name;
  std::string message = "unknown material model " + quote_value(name);
  std::vector<std::string> names;
  for (const MaterialModelInfo& info : material_models()) names.emplace_back(info.name);
  const std::string best = closest_name(name, names);
  if (!best.empty()) message += " (did you mean '" + best + "'?)";
  throw InputError(path, message + "; expected one of: " + material_model_names());
}

/// The material object at `path`: {"model": name, <its declared parameters>…} or {"model": name,
/// "youngs_modulus": E, "poisson_ratio": ν}. A missing parameter takes `base`'s value when `base`
/// has the same model (a region inherits the body's values), else the declared default.
Material read_material(const json& j, const std::string& path, const Material* base = nullptr) {
  expect_object(j, path);
  Material m = base ? *base : Material{};
  if (const json* v = member(j, "model")) m.model = read_material_model(*v, child(path, "model"));
  const MaterialModelInfo* info = find_material_model(m.model);
  if (!info) throw InputError(child(path, "model"), "unknown material model " + quote_value(m.model));
  if (!base || base->model != m.model) m = Material::defaults(m.model);
  // The keys come from the model's parameter list; a key of another model is named as such.
  std::vector<std::string> allowed{"model", "youngs_modulus", "poisson_ratio"};
  for (const MaterialParameter& p : info->parameters) allowed.emplace_back(p.name);
  for (const auto& item : j.items()) {
    const std::string& key = item.key();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string message = key.size() > 80 ? "unknown key of " + std::to_string(key.size()) + " bytes"
                                          : "unknown key " + quote_value(key);
    std::string params;
    for (const MaterialParameter& p : info->parameters) params += (params.empty() ? "" : ", ") + std::string(p.name);
    const std::string best = closest_name(key, allowed);
    if (!best.empty()) message += "; did you mean '" + best + "'?";
    else message += "; expected one of: model, " + params + ", youngs_modulus, poisson_ratio";
    for (const MaterialModelInfo& other : material_models())
      if (&other != info && other.index(key) >= 0) {
        message += " ('" + key + "' is a parameter of '" + other.name + "'; '" + info->name + "' has " + params + ")";
        break;
      }
    throw InputError(child(path, key), message);
  }
  bool lame = false;
  for (const MaterialParameter& p : info->parameters) lame |= j.contains(p.name);
  const bool engineering = j.contains("youngs_modulus") || j.contains("poisson_ratio");
  if (lame && engineering) {
    std::string params;
    for (const MaterialParameter& p : info->parameters)
      params += (params.empty() ? "'" : (&p == &info->parameters.back() ? "' and '" : "', '")) + std::string(p.name);
    throw InputError(path, "give either " + params + "' or 'youngs_modulus' and 'poisson_ratio', not a mix");
  }
  if (engineering) {
    const double E = read_number(required_member(j, path, "youngs_modulus", "required with 'poisson_ratio'"),
                                 child(path, "youngs_modulus"));
    const double nu = read_number(required_member(j, path, "poisson_ratio", "required with 'youngs_modulus'"),
                                  child(path, "poisson_ratio"));
    if (!(E > 0)) throw InputError(child(path, "youngs_modulus"), "must be positive, got " + number_text(E));
    // ν ≤ 0 gives κ ≤ 0 (the energy would not be convex in ln J); ν → 0.5 makes κ blow up.
    if (!(nu > 0 && nu < 0.5))
      throw InputError(child(path, "poisson_ratio"), "must lie strictly between 0 and 0.5, got " + number_text(nu));
    // Each model's own small-strain inverse, straight from the registry's table.
    const Material converted{m.model, info->from_lame(lame_from_youngs(E, nu))};
    // E near the largest double, or ν near 0.5, overflows the conversion; report it here, at E.
    std::string values;
    bool in_range = true;
    for (std::size_t i = 0; i < converted.values.size(); ++i) {
      const double modulus = converted.values[i];
      const std::string name = info->parameters[i].name;
      values += (values.empty() ? "" : (i + 1 == converted.values.size() ? " and " : ", ")) +
                (name == "mu" ? std::string("μ") : name == "kappa" ? std::string("κ") : name) + " = " +
                number_text(modulus);
      const bool allowed_zero = modulus == 0.0 && info->parameters[i].min_inclusive; // c01 = 0, say
      in_range &= std::isfinite(modulus) && (allowed_zero || (modulus <= std::pow(10.0, kScaleLimitExponent) &&
                                                              modulus >= std::pow(10.0, -kScaleLimitExponent)));
    }
    if (!in_range)
      throw InputError(child(path, "youngs_modulus"),
                       "E = " + number_text(E) + " with ν = " + number_text(nu) + " gives " + values +
                           " (plane strain), outside 1e±150: the elastic forces and stiffnesses would "
                           "overflow or underflow");
    return converted;
  }
  for (std::size_t i = 0; i < info->parameters.size(); ++i) {
    const MaterialParameter& p = info->parameters[i];
    const json* v = member(j, p.name);
    if (!v) continue;
    const double value = read_number(*v, child(path, p.name));
    if (!p.accepts(value)) {
      const bool positive = p.min == 0.0 && !p.min_inclusive && !std::isfinite(p.max);
      throw InputError(child(path, p.name),
                       positive ? "must be positive, got " + number_text(value)
                                : "must be " + p.bounds_text() + ", got " + number_text(value));
    }
    m.values[i] = value;
  }
  return m;
}


// ---------------------------------------------------------------------------------------------
// Selections: the node sets handles, loads, features, cable points and cavities choose.

bool read_bool(const json& j, const std::string& path);


std::vector<int> read_node_list(const json& j, const std::string& path, int num_nodes) {
  expect_array(j, path);
  std::vector<int> nodes;
  for (size_t k = 0; k < j.size(); ++k)
    nodes.push_back(read_node(j[k], child(path, k), num_nodes));
  return nodes;
}

/// The keys that select nodes by geometry or name; an object holding one of them is a selection.
constexpr const char* kSelectionKeys[] = {"group", "box", "circle", "polygon", "boundary"};

/// The selection key present in `obj` ("" when none); more than one is an error.
std::string selection_key(const json& obj, const std::string& path) {
  std::string found;
  for (const char* key : kSelectionKeys)
    if (obj.contains(key)) {
      if (!found.empty()) throw InputError(path, "give one selection, not both '" + found + "' and '" + key + "'");
      found = key;
    }
  return found;
}

/// The groups named `name` (several when Gmsh has groups of one name in several dimensions);
/// an unknown name is an error suggesting a close one.
std::vector<const MeshGroup*> find_groups(const json& j, const std::string& path, const Body& body) {
  const std::string name = read_string(j, path);
  std::vector<const MeshGroup*> found;
  std::vector<std::string> names;
  for (const MeshGroup& g : body.groups) {
    if (g.name == name) found.push_back(&g);
    if (std::find(names.begin(), names.end(), g.name) == names.end()) names.push_back(g.name);
  }
  if (!found.empty()) return found;
  if (names.empty())
    throw InputError(path, "unknown group " + quote_value(name) + ": the mesh has no groups (a Gmsh file's physical groups, an "
                                                      "outline's 'outline' and 'hole<k>', or an explicit mesh's 'groups')");
  std::string message = "unknown group " + quote_value(name);
  const std::string best = closest_name(name, names);
  if (!best.empty()) message += "; did you mean '" + best + "'?";
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  throw InputError(path, message + (best.empty() ? "; the mesh's groups are: " : " (groups: ") + list +
                             (best.empty() ? "" : ")"));
}

/// Nodes whose rest position lies in the closed box [[xmin, ymin], [xmax, ymax]].
std::vector<int> read_box(const json& j, const std::string& path, const Mesh& mesh) {
  expect_array_of(j, path, 2, "[[xmin, ymin], [xmax, ymax]]");
  const Eigen::Vector2d lo = read_vec2(j[0], child(path, 0)), hi = read_vec2(j[1], child(path, 1));
  if (lo.x() > hi.x() || lo.y() > hi.y())
    throw InputError(path, "min corner " + point_text(lo) + " exceeds max corner " + point_text(hi));
  std::vector<int> nodes;
  for (int i = 0; i < mesh.num_nodes(); ++i) {
    const Eigen::Vector2d X = node(mesh.rest, i);
    if ((X.array() >= lo.array()).all() && (X.array() <= hi.array()).all()) nodes.push_back(i);
  }
  if (nodes.empty()) throw InputError(path, "box selects no node");
  return nodes;
}

/// Bounding-box diagonal of the rest mesh: the scale of the selections' tolerances.
double mesh_scale(const Mesh& mesh) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int i = 0; i < mesh.num_nodes(); ++i) lo = lo.cwiseMin(node(mesh.rest, i)), hi = hi.cwiseMax(node(mesh.rest, i));
  return (hi - lo).norm();
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// p inside the polygon or within `tol` of its boundary.
bool in_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p, double tol) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d a = poly[j], b = poly[i];
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    if ((a + t * ab - p).norm() <= tol) return true;
    if ((b.y() > p.y()) != (a.y() > p.y()) && p.x() < (a.x() - b.x()) * (p.y() - b.y()) / (a.y() - b.y()) + b.x())
      in = !in;
  }
  return in;
}

/// The nodes chosen by the selection key `key` of `obj` (path: obj's path), sorted, never empty.
std::vector<int> read_selection(const json& obj, const std::string& path, const std::string& key, const Body& body) {
  const Mesh& mesh = body.mesh;
  const std::string p = child(path, key);
  const json& j = obj[key];
  const double tol = 1e-12 * mesh_scale(mesh); // nodes exactly on a circle or polygon edge count despite round-off
  std::vector<int> nodes;
  if (key == "box") return read_box(j, p, mesh);
  if (key == "group") {
    for (const MeshGroup* g : find_groups(j, p, body)) {
      const std::vector<int> n = group_nodes(*g, mesh);
      nodes.insert(nodes.end(), n.begin(), n.end());
    }
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  } else if (key == "circle") {
    expect_object(j, p);
    check_keys(j, p, {"center", "radius"});
    const Eigen::Vector2d c = read_vec2(required_member(j, p, "center"), child(p, "center"));
    const double r = read_positive(required_member(j, p, "radius"), child(p, "radius"));
    for (int i = 0; i < mesh.num_nodes(); ++i)
      if ((node(mesh.rest, i) - c).norm() <= r + tol) nodes.push_back(i);
  } else if (key == "polygon") {
    const std::vector<Eigen::Vector2d> poly = read_vec2_list(j, p);
    if (poly.size() < 3) throw InputError(p, "a polygon needs at least 3 vertices, got " + std::to_string(poly.size()));
    for (int i = 0; i < mesh.num_nodes(); ++i)
      if (in_polygon(poly, node(mesh.rest, i), tol)) nodes.push_back(i);
  } else { // boundary
    if (!read_bool(j, p)) throw InputError(p, "only \"boundary\": true selects (the nodes on the mesh's boundary)");
    for (const auto& e : mesh_boundary_edges(mesh)) nodes.insert(nodes.end(), e.begin(), e.end());
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  }
  if (nodes.empty()) throw InputError(p, key + " selects no node");
  return nodes;
}

/// The triangles of a region's selection: {"triangles": [t, …]}, {"group": name} (a Gmsh physical
/// surface's triangles; a point or line group selects the triangles whose three nodes it holds),
/// {"box": …} or {"polygon": …} (the triangles whose centroid lies inside). Sorted, never empty.
std::vector<int> read_region_triangles(const json& obj, const std::string& path, const std::string& key,
                                       const Body& body) {
  const Mesh& mesh = body.mesh;
  const std::string p = child(path, key);
  const json& j = obj[key];
  std::vector<int> tris;
  auto centroid = [&](int t) {
    const auto& tri = mesh.triangles[static_cast<std::size_t>(t)];
    return ((node(mesh.rest, tri[0]) + node(mesh.rest, tri[1]) + node(mesh.rest, tri[2])) / 3.0).eval();
  };
  if (key == "triangles") {
    expect_array(j, p);
    for (std::size_t k = 0; k < j.size(); ++k) {
      const int t = read_int(j[k], child(p, k));
      if (t < 0 || t >= mesh.num_triangles())
        throw InputError(child(p, k), "triangle " + std::to_string(t) + " out of range [0, " +
                                          std::to_string(mesh.num_triangles()) + ")");
      tris.push_back(t);
    }
  } else if (key == "group") {
    for (const MeshGroup* g : find_groups(j, p, body)) {
      if (g->dim == 2) {
        tris.insert(tris.end(), g->triangles.begin(), g->triangles.end());
        continue;
      }
      std::vector<char> in(static_cast<std::size_t>(mesh.num_nodes()), 0);
      for (const int i : group_nodes(*g, mesh)) in[static_cast<std::size_t>(i)] = 1;
      for (int t = 0; t < mesh.num_triangles(); ++t) {
        const auto& tri = mesh.triangles[static_cast<std::size_t>(t)];
        if (in[tri[0]] && in[tri[1]] && in[tri[2]]) tris.push_back(t);
      }
    }
  } else if (key == "box") {
    expect_array_of(j, p, 2, "[[xmin, ymin], [xmax, ymax]]");
    const Eigen::Vector2d lo = read_vec2(j[0], child(p, 0)), hi = read_vec2(j[1], child(p, 1));
    if (lo.x() > hi.x() || lo.y() > hi.y())
      throw InputError(p, "min corner " + point_text(lo) + " exceeds max corner " + point_text(hi));
    for (int t = 0; t < mesh.num_triangles(); ++t) {
      const Eigen::Vector2d c = centroid(t);
      if ((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all()) tris.push_back(t);
    }
  } else { // polygon
    const std::vector<Eigen::Vector2d> poly = read_vec2_list(j, p);
    if (poly.size() < 3) throw InputError(p, "a polygon needs at least 3 vertices, got " + std::to_string(poly.size()));
    const double tol = 1e-12 * mesh_scale(mesh);
    for (int t = 0; t < mesh.num_triangles(); ++t)
      if (in_polygon(poly, centroid(t), tol)) tris.push_back(t);
  }
  std::sort(tris.begin(), tris.end());
  tris.erase(std::unique(tris.begin(), tris.end()), tris.end());
  if (tris.empty()) throw InputError(p, key + " selects no triangle");
  return tris;
}

/// "materials": [{selection, "model": …, parameters…}, …]: per-region materials. A region's
/// parameters default to the body's "material" when the model is the same, else to the model's
/// declared defaults.
std::vector<MaterialRegion> read_regions(const json& j, const std::string& path, const Body& body,
                                         const Material& base) {
  expect_array(j, path);
  std::vector<MaterialRegion> regions;
  for (std::size_t r = 0; r < j.size(); ++r) {
    const std::string p = child(path, r);
    const json& e = j[r];
    expect_object(e, p);
    std::string key;
    json material = json::object();
    for (const auto& item : e.items()) {
      const std::string& k = item.key();
      if (k == "triangles" || k == "group" || k == "box" || k == "polygon") {
        if (!key.empty()) throw InputError(p, "give one selection, not both '" + key + "' and '" + k + "'");
        key = k;
      } else {
        material[k] = item.value();
      }
    }
    if (key.empty()) throw InputError(p, "missing the triangles: give 'group', 'box', 'polygon' or 'triangles'");
    MaterialRegion region;
    region.triangles = read_region_triangles(e, p, key, body);
    region.material = read_material(material, p, &base);
    regions.push_back(std::move(region));
  }
  return regions;
}

/// "nodes": [i, …] or one selection key: the node set of a handle or a load.
std::vector<int> read_node_set(const json& obj, const std::string& path, const Body& body, const char* what) {
  const std::string key = selection_key(obj, path);
  if (obj.contains("nodes") == !key.empty())
    throw InputError(path, std::string("give exactly one of 'nodes', 'box', 'group', 'circle', 'polygon' or 'boundary'") +
                               " (the " + what + "'s nodes)");
  if (!key.empty()) return read_selection(obj, path, key, body);
  if (obj["nodes"].is_object()) {
    // "nodes": {"group": "left"}: the same selection, one level down.
    const json& sel = obj["nodes"];
    const std::string p = child(path, "nodes");
    check_keys(sel, p, {"group", "box", "circle", "polygon", "boundary"});
    const std::string inner = selection_key(sel, p);
    if (inner.empty()) throw InputError(p, "expected a selection: 'group', 'box', 'circle', 'polygon' or 'boundary'");
    return read_selection(sel, p, inner, body);
  }
  std::vector<int> nodes = read_node_list(obj["nodes"], child(path, "nodes"), body.num_nodes());
  if (nodes.empty()) throw InputError(child(path, "nodes"), std::string(what) + " has no nodes");
  return nodes;
}

// ---------------------------------------------------------------------------------------------
// "handles", "loads"

/// A range [lo, hi] of one control; null stands for an infinite end ([0, null] is [0, ∞)).
Range read_range(const json& j, const std::string& path) {
  expect_array_of(j, path, 2, "[lo, hi] (an array of 2 numbers or null)");
  Range r;
  if (!j[0].is_null()) r.lower = read_number(j[0], child(path, 0));
  if (!j[1].is_null()) r.upper = read_number(j[1], child(path, 1));
  if (r.lower > r.upper)
    throw InputError(path, "lower bound " + number_text(r.lower) + " exceeds upper bound " + number_text(r.upper));
  return r;
}

Handle read_handle(const json& j, const std::string& path, const Body& body) {
  const Mesh& mesh = body.mesh;
  expect_object(j, path);
  check_keys(j, path,
             {"nodes", "box", "group", "circle", "polygon", "boundary", "center", "fixed", "x_range", "y_range",
              "angle_range"});
  Handle h;
  h.nodes = read_node_set(j, path, body, "handle");
  if (const json* c = member(j, "center")) {
    h.center = read_vec2(*c, child(path, "center"));
  } else {
    h.center = Eigen::Vector2d::Zero();
    for (int i : h.nodes)
      h.center += node(mesh.rest, i);
    h.center /= static_cast<double>(h.nodes.size());
  }
  if (const json* v = member(j, "fixed")) h.fixed = read_bool(*v, child(path, "fixed"));
  if (const json* v = member(j, "x_range")) h.x_range = read_range(*v, child(path, "x_range"));
  if (const json* v = member(j, "y_range")) h.y_range = read_range(*v, child(path, "y_range"));
  if (const json* v = member(j, "angle_range")) h.angle_range = read_range(*v, child(path, "angle_range"));
  if (h.fixed)
    for (const char* key : {"x_range", "y_range", "angle_range"})
      if (j.contains(key)) throw InputError(child(path, key), "a fixed handle has no controls to bound");
  return h;
}

std::vector<Handle> read_handles(const json& j, const std::string& path, const Body& body) {
  expect_array(j, path);
  std::vector<Handle> handles;
  for (size_t k = 0; k < j.size(); ++k)
    handles.push_back(read_handle(j[k], child(path, k), body));
  return handles;
}

Feature point_feature(const Eigen::Vector2d& p, const Mesh& mesh, const std::string& path);

/// One entry of "loads", as the nodal loads it resolves to:
///   {"node": i, "force": f}            f on node i;
///   {"point": [x, y], "force": f}      f spread over the rest triangle holding the point, w_k f on
///                                      its node k (barycentric weights w: the consistent load);
///   {"nodes" | selection, "force": f}  f on each selected node;
///   {"nodes" | selection, "traction": t}  a dead load t per unit rest length on the boundary edges
///                                      whose two nodes are selected: t·ℓ/2 on each end of an edge
///                                      of rest length ℓ (the consistent load of linear elements).
std::vector<Load> read_load(const json& j, const std::string& p, const Body& body) {
  const Mesh& mesh = body.mesh;
  expect_object(j, p);
  check_keys(j, p, {"node", "point", "nodes", "group", "box", "circle", "polygon", "boundary", "force", "traction"});
  if (j.contains("force") == j.contains("traction")) throw InputError(p, "give exactly one of 'force' or 'traction'");
  const std::string key = selection_key(j, p);
  const bool has_set = j.contains("nodes") || !key.empty();
  std::vector<Load> loads;
  if (const json* t = member(j, "traction")) {
    const Eigen::Vector2d traction = read_vec2(*t, child(p, "traction"));
    for (const char* k : {"node", "point"})
      if (j.contains(k))
        throw InputError(child(p, k), "a traction acts on edges: select their nodes with 'group' (or 'nodes', 'box', …)");
    if (!has_set) throw InputError(p, "a traction needs the nodes of its edges: 'group' (or 'nodes', 'box', …)");
    const std::vector<int> nodes = read_node_set(j, p, body, "traction");
    std::vector<bool> in(mesh.num_nodes(), false);
    for (int i : nodes) in[i] = true;
    std::map<int, Eigen::Vector2d> nodal;
    for (const auto& e : mesh_boundary_edges(mesh)) {
      if (!in[e[0]] || !in[e[1]]) continue;
      const double length = (node(mesh.rest, e[1]) - node(mesh.rest, e[0])).norm();
      for (int i : e) {
        auto [it, fresh] = nodal.try_emplace(i, Eigen::Vector2d::Zero());
        it->second += 0.5 * length * traction;
      }
    }
    if (nodal.empty())
      throw InputError(child(p, j.contains("nodes") ? "nodes" : key),
                       "no boundary edge has both nodes in the selection: a traction acts on edges of the mesh's boundary");
    for (const auto& [i, f] : nodal) loads.push_back({i, f});
    return loads;
  }
  const Eigen::Vector2d force = read_vec2(j["force"], child(p, "force"));
  const int forms = int(j.contains("node")) + int(j.contains("point")) + int(has_set);
  if (forms == 0) throw InputError(child(p, "node"), "missing (or 'point', 'nodes' or a selection such as 'group')");
  if (forms != 1)
    throw InputError(p, "give exactly one of 'node', 'point', 'nodes' or a selection ('group', 'box', 'circle', "
                        "'polygon', 'boundary')");
  if (const json* v = member(j, "node")) {
    loads.push_back({read_node(*v, child(p, "node"), mesh.num_nodes()), force});
  } else if (const json* v = member(j, "point")) {
    const std::string pp = child(p, "point");
    const Feature f = point_feature(read_vec2(*v, pp), mesh, pp);
    for (int k = 0; k < 3; ++k)
      if (f.weights[k] != 0.0) loads.push_back({f.nodes[k], f.weights[k] * force});
  } else {
    for (int i : read_node_set(j, p, body, "load")) loads.push_back({i, force});
  }
  return loads;
}

std::vector<Load> read_loads(const json& j, const std::string& path, const Body& body) {
  expect_array(j, path);
  std::vector<Load> loads;
  for (size_t k = 0; k < j.size(); ++k) {
    const std::vector<Load> more = read_load(j[k], child(path, k), body);
    loads.insert(loads.end(), more.begin(), more.end());
  }
  return loads;
}

// ---------------------------------------------------------------------------------------------
// "features", "targets", "control"

Feature node_feature(int i) {
  Feature f;
  f.nodes = {i, i, i};
  f.weights = Eigen::Vector3d(1.0, 0.0, 0.0);
  return f;
}

/// The rest-space point p as a feature: the barycentric weights of the triangle holding it. Of
/// several candidates (p on a shared edge or vertex) it takes the one where p is most interior.
Feature point_feature(const Eigen::Vector2d& p, const Mesh& mesh, const std::string& path) {
  std::optional<Feature> best;
  double best_min = -std::numeric_limits<double>::infinity();
  for (const auto& t : mesh.triangles) {
    Eigen::Matrix2d Dm;
    Dm.col(0) = node(mesh.rest, t[1]) - node(mesh.rest, t[0]);
    Dm.col(1) = node(mesh.rest, t[2]) - node(mesh.rest, t[0]);
    const Eigen::Vector2d l = Dm.inverse() * (p - node(mesh.rest, t[0]));
    const Eigen::Vector3d w(1.0 - l.x() - l.y(), l.x(), l.y());
    if (w.minCoeff() >= -1e-12 && w.minCoeff() > best_min) {
      best_min = w.minCoeff();
      best = Feature{t, w};
    }
  }
  if (!best) throw InputError(path, "point " + point_text(p) + " lies outside the mesh");
  return *best;
}

/// The explicit form scene_to_json writes: {"nodes": [a, b, c], "weights": [w0, w1, w2]}.
Feature weighted_feature(const json& j, const std::string& path, const Mesh& mesh) {
  const std::string npath = child(path, "nodes"), wpath = child(path, "weights");
  const json& nodes = required_member(j, path, "nodes", "required with 'weights'");
  const json& weights = required_member(j, path, "weights", "required with 'nodes'");
  expect_array_of(nodes, npath, 3, "an array of 3 node indices");
  expect_array_of(weights, wpath, 3, "an array of 3 numbers");
  Feature f;
  for (size_t k = 0; k < 3; ++k) {
    f.nodes[k] = read_node(nodes[k], child(npath, k), mesh.num_nodes());
    f.weights[k] = read_number(weights[k], child(wpath, k));
  }
  // Weights off a partition of unity would make s(x) move under a rigid translation of the body.
  if (std::abs(f.weights.sum() - 1.0) > 1e-9)
    throw InputError(wpath, "weights must sum to 1, got " + number_text(f.weights.sum()));
  return f;
}

/// A feature or cable point: {"node": i}, {"point": [x, y]}, {"nodes", "weights"}, or a selection
/// of exactly one node (typically {"group": name} of a Gmsh physical point).
Feature read_feature(const json& j, const std::string& path, const Body& body) {
  const Mesh& mesh = body.mesh;
  expect_object(j, path);
  check_keys(j, path, {"node", "point", "nodes", "weights", "group", "box", "circle", "polygon", "boundary"});
  const std::string key = selection_key(j, path);
  const int forms = int(j.contains("node")) + int(j.contains("point")) +
                    int(j.contains("nodes") || j.contains("weights")) + int(!key.empty());
  if (forms != 1)
    throw InputError(path, "give exactly one of 'node', 'point', 'nodes' with 'weights', or a selection of one node "
                           "('group', 'box', 'circle', 'polygon')");
  if (const json* v = member(j, "node")) return node_feature(read_node(*v, child(path, "node"), mesh.num_nodes()));
  if (const json* v = member(j, "point")) {
    const std::string p = child(path, "point");
    return point_feature(read_vec2(*v, p), mesh, p);
  }
  if (!key.empty()) {
    const std::vector<int> nodes = read_selection(j, path, key, body);
    if (nodes.size() != 1)
      throw InputError(child(path, key), key + " selects " + std::to_string(nodes.size()) +
                                             " nodes; a point is one node (select one, e.g. a Gmsh physical point, "
                                             "or use 'point')");
    return node_feature(nodes[0]);
  }
  return weighted_feature(j, path, mesh);
}

std::vector<Feature> read_features(const json& j, const std::string& path, const Body& body) {
  expect_array(j, path);
  std::vector<Feature> features;
  for (size_t k = 0; k < j.size(); ++k)
    features.push_back(read_feature(j[k], child(path, k), body));
  return features;
}

Eigen::VectorXd read_control(const json& j, const std::string& path) {
  expect_array(j, path);
  Eigen::VectorXd u(j.size());
  for (size_t k = 0; k < j.size(); ++k)
    u[static_cast<Eigen::Index>(k)] = read_number(j[k], child(path, k));
  return u;
}

// ---------------------------------------------------------------------------------------------
// "ik"

/// A name from `table`; unknown names are errors listing the allowed ones.
template <class Enum, size_t N>
Enum read_name(const json& j, const std::string& path, const char* what,
               const std::pair<Enum, const char*> (&table)[N]) {
  const std::string name = read_string(j, path);
  Enum e{};
  if (!value_of(table, name, e))
    throw InputError(path, "unknown " + std::string(what) + " " + quote_value(name) + "; expected one of: " + name_list(table));
  return e;
}

bool read_bool(const json& j, const std::string& path) {
  if (!j.is_boolean()) wrong_type(j, path, "a boolean");
  return j.get<bool>();
}

RegularizerSettings read_regularizer(const json& j, const std::string& path) {
  expect_object(j, path);
  check_keys(j, path, {"kind", "weight", "continuation", "continuation_factor", "continuation_stages"});
  RegularizerSettings r;
  if (const json* v = member(j, "kind"))
    r.kind = read_name(*v, child(path, "kind"), "regularizer kind", kRegularizerNames);
  if (const json* v = member(j, "weight")) {
    r.weight = read_number(*v, child(path, "weight"));
    if (r.weight < 0) throw InputError(child(path, "weight"), "must be >= 0, got " + number_text(r.weight));
  }
  if (const json* v = member(j, "continuation")) r.continuation = read_bool(*v, child(path, "continuation"));
  if (const json* v = member(j, "continuation_factor")) {
    r.continuation_factor = read_number(*v, child(path, "continuation_factor"));
    if (!(r.continuation_factor > 0 && r.continuation_factor < 1))
      throw InputError(child(path, "continuation_factor"),
                       "must lie strictly between 0 and 1, got " + number_text(r.continuation_factor));
  }
  if (const json* v = member(j, "continuation_stages")) {
    r.continuation_stages = read_int(*v, child(path, "continuation_stages"));
    if (r.continuation_stages < 0)
      throw InputError(child(path, "continuation_stages"),
                       "must be >= 0, got " + std::to_string(r.continuation_stages));
  }
  return r;
}

IkSettings read_ik(const json& j, const std::string& path) {
  expect_object(j, path);
  check_keys(j, path, {"method", "gradient", "regularizer", "max_iterations", "tolerance", "fd_step"});
  IkSettings ik;
  if (const json* v = member(j, "method")) ik.method = read_name(*v, child(path, "method"), "method", kMethodNames);
  if (const json* v = member(j, "gradient"))
    ik.gradient = read_name(*v, child(path, "gradient"), "gradient", kGradientNames);
  if (const json* v = member(j, "regularizer")) ik.regularizer = read_regularizer(*v, child(path, "regularizer"));
  if (const json* v = member(j, "max_iterations")) {
    ik.max_iterations = read_int(*v, child(path, "max_iterations"));
    if (ik.max_iterations <= 0)
      throw InputError(child(path, "max_iterations"), "must be positive, got " + std::to_string(ik.max_iterations));
  }
  if (const json* v = member(j, "tolerance")) ik.tolerance = read_positive(*v, child(path, "tolerance"));
  if (const json* v = member(j, "fd_step")) ik.fd_step = read_positive(*v, child(path, "fd_step"));
  return ik;
}

// ---------------------------------------------------------------------------------------------
// Whole documents.

/// Parses JSON text into `doc` (detail::parse_json_tree: freed without allocating on every path,
/// so running out of memory stays a std::bad_alloc). Syntax errors are reported at `source` ("" or
/// the file name) with the byte; two errors nlohmann cannot place at the JSON pointer of the value
/// being read: a repeated key (which it would silently resolve to the last value, as suspicious as
/// a typo) and a number overflowing a double. Offending tokens are cut in the messages
/// (detail::json_excerpt).
void parse_json(const std::string& text, const std::string& source, detail::JsonTree<json>& doc) {
  // nlohmann stops at a NUL byte as at the end of input, so text after one would go unread.
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw InputError(source, "malformed JSON (byte " + std::to_string(nul + 1) +
                                 "): a NUL byte; JSON text has none, and nothing may follow the value");
  detail::JsonSyntaxError error;
  if (detail::parse_json_tree(text, doc, error)) return;
  if (!error.duplicate.empty()) throw InputError(error.path, "duplicate key '" + error.duplicate + "'");
  // A literal beyond double range (1e400): nlohmann refuses it rather than returning inf.
  if (error.id == 406) throw InputError(error.path, "number is not finite (" + error.message + ")");
  throw InputError(source, "malformed JSON (byte " + std::to_string(error.byte) + "): " + error.message);
}

/// Rest positions of the features: the default targets ("reach where you already are").
std::vector<Eigen::Vector2d> rest_positions(const std::vector<Feature>& features, const Mesh& mesh) {
  std::vector<Eigen::Vector2d> out;
  for (const Feature& f : features)
    out.push_back(f.position(mesh.rest));
  return out;
}

Scene scene_from_json(const json& doc, const std::string& base_dir, SceneLoadTimings* timings = nullptr) {
  expect_object(doc, "");
  std::vector<std::string> keys{"name", "description", "mesh", "material", "materials", "density", "gravity",
                                "pin_stiffness", "pin_mode",    "handles"};
  for (const ActuatorKind* kind : actuator_kinds()) keys.push_back(kind->json_key); // "cables", "cavities", …
  keys.insert(keys.end(), {"loads", "features", "targets", "control", "timestep", "ik"});
  check_keys(doc, "", keys);
  for (const char* key : {"name", "description"})
    if (const json* v = member(doc, key)) read_string(*v, child("", key));

  Scene s = default_scene();
  MeshSource source{s.mesh, BarSpec{}, {}, {}, {}};
  const auto mesh_start = std::chrono::steady_clock::now();
  if (const json* v = member(doc, "mesh")) source = read_mesh(*v, "/mesh", base_dir);
  if (timings)
    timings->mesh_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - mesh_start).count();
  s.mesh = source.mesh;
  s.bar = source.bar;
  s.groups = source.groups;
  s.mesh_file = source.file;
  s.warnings = source.warnings;
  // Checked now so that a bad mesh is reported as such, not as a symptom (a point "outside" it);
  // a bar's unrepresentable geometry first, at the bar's own keys.
  detail::check_mesh_scales(s);
  detail::validate_mesh(s.mesh);
  const Body body{s.mesh, s.groups};

  if (const json* v = member(doc, "material")) s.material = read_material(*v, "/material");
  if (const json* v = member(doc, "materials")) s.regions = read_regions(*v, "/materials", body, s.material);
  if (const json* v = member(doc, "density")) s.density = read_positive(*v, "/density");
  if (const json* v = member(doc, "gravity")) s.gravity = read_vec2(*v, "/gravity");
  if (const json* v = member(doc, "pin_stiffness")) s.pin_stiffness = read_positive(*v, "/pin_stiffness");
  if (const json* v = member(doc, "pin_mode")) s.pin_mode = read_name(*v, "/pin_mode", "pin mode", kPinModeNames);
  if (const json* v = member(doc, "timestep")) s.timestep = read_positive(*v, "/timestep");

  // An explicit mesh has no natural "ends": it gets handles and features only if it names them.
  const json* handles = member(doc, "handles");
  s.handles = handles      ? read_handles(*handles, "/handles", body)
              : source.bar ? detail::default_bar_handles(*source.bar, s.mesh)
                           : std::vector<Handle>{};
  for (const ActuatorKind* kind : actuator_kinds()) {
    const json* v = member(doc, kind->json_key);
    if (!v) continue;
    const std::string path = child("", kind->json_key);
    expect_array(*v, path);
    for (size_t k = 0; k < v->size(); ++k) s.actuators.push_back(kind->parse((*v)[k], child(path, k), s));
  }
  const json* loads = member(doc, "loads");
  s.loads = loads ? read_loads(*loads, "/loads", body) : std::vector<Load>{};
  const json* features = member(doc, "features");
  s.features = features     ? read_features(*features, "/features", body)
               : source.bar ? detail::default_bar_features(*source.bar)
                            : std::vector<Feature>{};
  const json* targets = member(doc, "targets");
  s.targets = targets ? read_vec2_list(*targets, "/targets") : rest_positions(s.features, s.mesh);
  const json* control = member(doc, "control");
  // Without "control": u = 0 moved into the bounds (a cable whose tension must be ≥ 1 starts at 1).
  s.control = control ? read_control(*control, "/control")
                      : [&] {
                          const ControlLayout layout = make_control_layout(s);
                          return layout.project(Eigen::VectorXd::Zero(layout.size()));
                        }();
  if (const json* v = member(doc, "ik")) s.ik = read_ik(*v, "/ik");

  const json* material = member(doc, "material");
  const bool engineering = material && material->is_object() && material->contains("youngs_modulus");
  // Before validate_scene (which checks the scales too, without knowing which keys were written).
  detail::check_scene_scales(s, engineering ? "/material/youngs_modulus" : "");
  validate_scene(s);
  return s;
}

Scene parse_scene_from(const std::string& text, const std::string& source, const std::string& base_dir) {
  detail::JsonTree<json> doc;
  parse_json(text, source, doc);
  return scene_from_json(doc.value, base_dir);
}

// ---------------------------------------------------------------------------------------------
// Writing.


/// {"model": name, <parameter>: value, …} in the model's parameter order.
ordered_json material_json(const Material& m) {
  ordered_json j = {{"model", m.model}};
  const MaterialModelInfo* info = m.info();
  for (std::size_t i = 0; i < m.values.size(); ++i)
    j[info && i < info->parameters.size() ? info->parameters[i].name : "value" + std::to_string(i)] = m.values[i];
  return j;
}

ordered_json scene_json(const Scene& s) {
  ordered_json mesh;
  mesh["vertices"] = ordered_json::array();
  for (int i = 0; i < s.mesh.num_nodes(); ++i)
    mesh["vertices"].push_back(vec2_json(node(s.mesh.rest, i)));
  mesh["triangles"] = ordered_json::array();
  for (const auto& t : s.mesh.triangles)
    mesh["triangles"].push_back(t);
  if (!s.groups.empty()) {
    mesh["groups"] = ordered_json::array();
    for (const MeshGroup& g : s.groups) {
      ordered_json gj = {{"name", g.name}};
      if (g.tag > 0) gj["tag"] = g.tag;
      if (g.dim == 0) gj["points"] = g.points;
      if (g.dim == 1) gj["edges"] = g.edges;
      if (g.dim == 2) gj["triangles"] = g.triangles;
      mesh["groups"].push_back(gj);
    }
  }

  auto bounded = [](const Range& r) { return std::isfinite(r.lower) || std::isfinite(r.upper); };
  ordered_json handles = ordered_json::array();
  for (const Handle& h : s.handles) {
    ordered_json hj = {{"nodes", h.nodes}, {"center", vec2_json(h.center)}};
    if (h.fixed) hj["fixed"] = true;
    if (bounded(h.x_range)) hj["x_range"] = range_json(h.x_range);
    if (bounded(h.y_range)) hj["y_range"] = range_json(h.y_range);
    if (bounded(h.angle_range)) hj["angle_range"] = range_json(h.angle_range);
    handles.push_back(hj);
  }
  ordered_json loads = ordered_json::array();
  for (const Load& l : s.loads)
    loads.push_back({{"node", l.node}, {"force", vec2_json(l.force)}});
  ordered_json features = ordered_json::array();
  for (const Feature& f : s.features)
    features.push_back({{"nodes", f.nodes}, {"weights", {f.weights[0], f.weights[1], f.weights[2]}}});
  ordered_json targets = ordered_json::array();
  for (const auto& t : s.targets)
    targets.push_back(vec2_json(t));

  ordered_json doc;
  doc["mesh"] = mesh;
  doc["material"] = material_json(s.material);
  if (!s.regions.empty()) {
    ordered_json regions = ordered_json::array();
    for (const MaterialRegion& r : s.regions) {
      ordered_json e = material_json(r.material);
      e["triangles"] = r.triangles;
      regions.push_back(e);
    }
    doc["materials"] = regions;
  }
  doc["density"] = s.density;
  doc["gravity"] = vec2_json(s.gravity);
  doc["pin_stiffness"] = s.pin_stiffness;
  doc["pin_mode"] = to_string(s.pin_mode);
  doc["handles"] = handles;
  for (const ActuatorKind* kind : actuator_kinds()) { // "cables", "cavities", …: in table order
    ordered_json list = ordered_json::array();
    for (const ActuatorSpec& a : s.actuators)
      if (a.kind() == kind) list.push_back(kind->write(a));
    if (!list.empty()) doc[kind->json_key] = list;
  }
  doc["loads"] = loads;
  doc["features"] = features;
  doc["targets"] = targets;
  doc["control"] = std::vector<double>(s.control.data(), s.control.data() + s.control.size());
  doc["timestep"] = s.timestep;
  const RegularizerSettings& r = s.ik.regularizer;
  doc["ik"] = {{"method", to_string(s.ik.method)},
               {"gradient", to_string(s.ik.gradient)},
               {"regularizer",
                {{"kind", to_string(r.kind)},
                 {"weight", r.weight},
                 {"continuation", r.continuation},
                 {"continuation_factor", r.continuation_factor},
                 {"continuation_stages", r.continuation_stages}}},
               {"max_iterations", s.ik.max_iterations},
               {"tolerance", s.ik.tolerance},
               {"fd_step", s.ik.fd_step}};
  return doc;
}

/// One-line rendering with spaces after separators: [0.5, 0.25], {"node": 3, "force": [0.0, 1.0]}.
std::string one_line(const ordered_json& j) {
  if (!j.is_structured()) return j.dump();
  std::string out(1, j.is_array() ? '[' : '{');
  bool first = true;
  for (const auto& [key, value] : j.items()) {
    out += first ? "" : ", ";
    if (j.is_object()) out += ordered_json(key).dump() + ": ";
    out += one_line(value);
    first = false;
  }
  return out + (j.is_array() ? ']' : '}');
}

/// Pretty-prints, keeping any value that fits in a short line on one line, so that a mesh reads
/// one vertex per line and a handle as {"nodes": [...], "center": [...]}.
void write_compact(std::ostream& out, const ordered_json& j, int indent) {
  constexpr size_t max_line = 80;
  if (const std::string line = one_line(j); !j.is_structured() || j.empty() || indent + line.size() <= max_line) {
    out << line;
    return;
  }
  const std::string pad(indent + 2, ' ');
  out << (j.is_array() ? "[\n" : "{\n");
  bool first = true;
  for (const auto& [key, value] : j.items()) {
    out << (first ? "" : ",\n") << pad;
    if (j.is_object()) out << ordered_json(key).dump() << ": ";
    write_compact(out, value, indent + 2);
    first = false;
  }
  out << '\n' << std::string(indent, ' ') << (j.is_array() ? ']' : '}');
}

ordered_json vec2_json(const Eigen::Vector2d& v) { return ordered_json::array({v.x(), v.y()}); }

ordered_json range_json(const Range& r) {
  ordered_json j = ordered_json::array();
  for (double v : {r.lower, r.upper}) j.push_back(std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr));
  return j;
}

ordered_json point_json(const Feature& f) {
  return ordered_json{{"nodes", f.nodes}, {"weights", {f.weights[0], f.weights[1], f.weights[2]}}};
}

} // namespace scene_parse

using namespace scene_parse;

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i)
    d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j)
    d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i)
    for (size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

std::string closest_name(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_distance = std::numeric_limits<size_t>::max();
  for (const std::string& c : candidates) {
    // The distance is at least the difference in length: a long word (a 10 MB key) is not compared.
    if (word.size() > c.size() + 2 || c.size() > word.size() + 2) continue;
    const size_t d = edit_distance(word, c);
    if (d < best_distance) best_distance = d, best = c;
  }
  return best_distance <= 2 && best_distance < word.size() ? best : std::string();
}

std::string read_text_file(const std::string& path) {
  const std::string problem = "cannot read file: ";
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (status.type() == std::filesystem::file_type::not_found) throw InputError(path, problem + "no such file");
  if (status.type() == std::filesystem::file_type::directory) throw InputError(path, problem + "it is a directory");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::string reason = errno != 0 ? std::strerror(errno) : "it cannot be opened";
    if (!reason.empty()) reason[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(reason[0])));
    throw InputError(path, problem + reason);
  }
  // Read in pieces into a string, not through an ostringstream: a stream swallows the bad_alloc
  // of a file too large for the memory left and returns its start, a "malformed" scene.
  std::string text;
  char piece[1 << 16];
  while (in.read(piece, sizeof piece) || in.gcount() > 0) text.append(piece, static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw InputError(path, problem + "read error");
  return text;
}

Scene parse_scene(const std::string& json_text) { return parse_scene_from(json_text, "", ""); }

Scene parse_scene(const std::string& json_text, const std::string& base_dir) {
  return parse_scene_from(json_text, "", base_dir);
}

Scene load_scene(const std::string& path_or_default) {
  if (path_or_default == "default") return default_scene();
  return parse_scene_from(read_text_file(path_or_default), path_or_default,
                          std::filesystem::path(path_or_default).parent_path().string());
}

Scene load_scene(const std::string& path_or_default, SceneLoadTimings& timings) {
  using clock = std::chrono::steady_clock;
  const auto ms_since = [](clock::time_point t) {
    return std::chrono::duration<double, std::milli>(clock::now() - t).count();
  };
  timings = SceneLoadTimings{};
  auto start = clock::now();
  if (path_or_default == "default") {
    Scene s = default_scene();
    timings.mesh_ms = ms_since(start);
    return s;
  }
  const std::string text = read_text_file(path_or_default);
  timings.read_ms = ms_since(start);
  start = clock::now();
  detail::JsonTree<json> doc;
  parse_json(text, path_or_default, doc);
  Scene s = scene_from_json(doc.value, std::filesystem::path(path_or_default).parent_path().string(), &timings);
  timings.parse_ms = ms_since(start) - timings.mesh_ms;
  return s;
}

std::string scene_to_json(const Scene& scene) {
  std::ostringstream out;
  write_compact(out, scene_json(scene), 0);
  out << '\n';
  return out.str();
}

} // namespace softmanip
