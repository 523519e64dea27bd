#pragma once
// softmanip's own reader of Gmsh MSH files (2.2 and 4.1, ASCII and binary): the subset softmanip
// needs, read strictly from a buffer, so that no byte sequence can crash the process (Gmsh's own
// reader is never given an untrusted file; see mesh_io.hpp). Also the step shared with meshing
// outlines: a Gmsh-numbered model (nodes, elements, entities' physical groups) made into an
// ImportedMesh.

#include "softmanip/io/mesh_io.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace softmanip::msh {

/// One element as listed in a file (or by Gmsh's model).
struct Element {
  std::uint64_t tag = 0;   ///< element tag
  std::uint64_t first = 0; ///< its node tags are Model::element_nodes[first …]
  int type = 0;            ///< Gmsh element type: 1 line, 2 triangle, 15 point, …
  int dim = 0;             ///< the dimension of its entity (that of its type)
  int entity = 0;          ///< its entity's tag (MSH 2.2: the elementary tag)
};

/// A mesh in Gmsh's numbering, before softmanip's renumbering.
struct Model {
  std::vector<std::uint64_t> node_tags;             ///< strictly increasing
  std::vector<double> coords;                       ///< x, y, z of node_tags[i] at 3i … 3i + 2
  std::vector<Element> elements;                    ///< tags unique
  std::vector<std::uint64_t> element_nodes;         ///< the elements' node tags, each defined in node_tags
  std::map<std::pair<int, int>, std::vector<int>> physicals; ///< (dim, entity tag) → its physical tags
  std::map<std::pair<int, int>, std::string> names;          ///< (dim, physical tag) → name
};

/// The nodes of an element of Gmsh type `type`; 0 for a type softmanip does not know.
int element_type_nodes(int type);
/// "type 3 (Quadrilateral 4)", or "type 999" for an unknown type.
std::string element_type_name(int type);

/// Parses an MSH 2.2 or 4.1 file's bytes; `file` names it in messages. Throws InputError(file,
/// "<section>, line N: <problem>") (byte offsets in binary files) for anything it does not read:
/// counts beyond what the rest of the file can hold (before allocating for them), tags out of
/// range or repeated, elements with undefined nodes, coordinates that are not finite or beyond
/// ±1e150, truncation, missing end markers. In MSH 2.2 an element listed once per physical group
/// of its entity (as Gmsh writes them) is kept once.
Model parse(std::string_view data, const std::string& file);

/// The body (linear triangles, compact node numbering, counter-clockwise) and the physical groups
/// of dimensions 0, 1, 2 of a model; see read_gmsh_file. Throws InputError(where, problem).
ImportedMesh import(const Model& model, const std::string& where);

} // namespace softmanip::msh
