#pragma once
// The contract of softmanip's MSH reader on arbitrary bytes, shared by the libFuzzer target
// (fuzz_msh.cpp), the corrupted-file corpus test (tests/core/test_msh_corpus.cpp) and the
// regression replay (tests/regressions/msh/): the bytes either read into a valid mesh, or are
// rejected with an InputError whose message names the file. Never a crash, never another exception.

#include "softmanip/io/mesh_io.hpp"
#include "softmanip/core/scene.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <new>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace softmanip::fuzz {

/// What is wrong with a mesh read_gmsh_data accepted ("" when nothing): node coordinates finite
/// and within ±1e150; triangles of three distinct valid nodes, counter-clockwise, every node used;
/// groups of dimension 0–2 with a non-empty name that JSON can hold, and valid members.
inline std::string imported_mesh_problem(const ImportedMesh& m) {
  const Mesh& mesh = m.mesh;
  const int n = mesh.num_nodes();
  if (mesh.rest.size() != 2 * n) return "rest has the wrong size";
  for (const double v : mesh.rest)
    if (!(std::abs(v) <= 1e150)) return "a coordinate beyond 1e150 or not finite";
  if (mesh.triangles.empty()) return "no triangles";
  std::vector<bool> used(static_cast<std::size_t>(n), false);
  for (const auto& t : mesh.triangles) {
    for (const int i : t) {
      if (i < 0 || i >= n) return "a triangle's node out of range";
      used[static_cast<std::size_t>(i)] = true;
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return "a triangle with a repeated node";
    if (!(signed_area(mesh.rest, t) > 0)) return "a triangle that is not counter-clockwise";
  }
  if (std::find(used.begin(), used.end(), false) != used.end()) return "a node that no triangle uses";
  if (m.reoriented < 0 || m.reoriented > mesh.num_triangles()) return "a reoriented count out of range";
  if (m.ignored_elements < 0 || (m.ignored_elements > 0) == m.ignored_summary.empty())
    return "ignored_elements and ignored_summary disagree";
  for (const MeshGroup& g : m.groups) {
    if (g.dim < 0 || g.dim > 2) return "a group of dimension " + std::to_string(g.dim);
    if (g.name.empty()) return "a group without a name";
    try {
      static_cast<void>(nlohmann::json(g.name).dump());
    } catch (const std::exception&) {
      return "a group name JSON cannot hold";
    }
    if (g.points.empty() && g.edges.empty() && g.triangles.empty()) return "an empty group";
    for (const int p : g.points)
      if (p < 0 || p >= n) return "a group point out of range";
    for (const auto& e : g.edges)
      if (e[0] < 0 || e[0] >= n || e[1] < 0 || e[1] >= n || e[0] == e[1]) return "a group edge out of range or degenerate";
    for (const int t : g.triangles)
      if (t < 0 || t >= mesh.num_triangles()) return "a group triangle out of range";
  }
  return "";
}

/// The fuzzers' check on one input ("" when the contract holds): read_gmsh_data either throws an
/// InputError naming the file ("fuzz.msh: …", at most 1000 characters) or returns a mesh without
/// problems (above) that gmsh_text writes and the reader reads back the same.
inline std::string msh_finding(std::string_view bytes) {
  const std::string name = "fuzz.msh";
  ImportedMesh m;
  try {
    m = read_gmsh_data(bytes, name);
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (what.rfind(name + ": ", 0) != 0) return "an InputError that does not name the file: " + what;
    if (what.size() > 1000) return "an InputError message of " + std::to_string(what.size()) + " characters";
    try {
      static_cast<void>(nlohmann::json(what).dump()); // valid UTF-8: it reaches terminals, JSON and Python
    } catch (const std::exception&) {
      return "an InputError message that is not valid UTF-8: " + what;
    }
    return "";
  } catch (const std::bad_alloc&) {
    return "std::bad_alloc on an input of " + std::to_string(bytes.size()) + " bytes";
  } catch (const std::exception& e) {
    return std::string("an exception other than InputError: ") + e.what();
  }
  if (std::string p = imported_mesh_problem(m); !p.empty()) return "accepted mesh: " + p;
  // Written as MSH 4.1 and read again: the same mesh and groups (as sets: the writer lists an
  // element once per combination of groups).
  ImportedMesh back;
  try {
    back = read_gmsh_data(gmsh_text(m.mesh, m.groups), name);
  } catch (const std::exception& e) {
    return std::string("the accepted mesh, written by gmsh_text, does not read back: ") + e.what();
  }
  if (back.mesh.rest != m.mesh.rest || back.mesh.triangles != m.mesh.triangles)
    return "the accepted mesh, written by gmsh_text, reads back different";
  if (back.groups.size() != m.groups.size()) return "the accepted mesh's groups read back different in number";
  for (std::size_t g = 0; g < m.groups.size(); ++g) {
    const MeshGroup &a = m.groups[g], &b = back.groups[g];
    const auto set_of = [](auto v) { return std::set<typename decltype(v)::value_type>(v.begin(), v.end()); };
    if (a.name != b.name || a.dim != b.dim || a.tag != b.tag || set_of(a.points) != set_of(b.points) ||
        set_of(a.edges) != set_of(b.edges) || set_of(a.triangles) != set_of(b.triangles))
      return "group '" + a.name + "' reads back different";
  }
  return "";
}

} // namespace softmanip::fuzz
