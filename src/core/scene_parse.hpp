#pragma once
// The scene parser's building blocks (defined in scene_json.cpp), shared with the actuator kinds'
// parsers and writers (src/actuators/*.cpp). Every reader takes the JSON value and its JSON
// pointer, and throws InputError(pointer, …) on the first problem.

#include "softmanip/core/scene.hpp"

#include <nlohmann/json.hpp>

#include <initializer_list>
#include <string>
#include <vector>

namespace softmanip::scene_parse {

using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;
using KeyList = std::initializer_list<const char*>;

// Paths and messages.
std::string child(const std::string& path, const std::string& key); ///< path + "/" + escaped key
std::string child(const std::string& path, size_t index);
std::string number_text(double v);
std::string point_text(const Eigen::Vector2d& p);   ///< "(x, y)"
std::string quote_value(const std::string& text);   ///< 'text', cut when long
[[noreturn]] void wrong_type(const json& j, const std::string& path, const std::string& expected);

// Typed access.
void expect_object(const json& j, const std::string& path);
void expect_array(const json& j, const std::string& path);
/// An array of exactly n elements.
void expect_array_of(const json& j, const std::string& path, size_t n, const std::string& what);
/// Rejects keys outside `allowed` ("did you mean …").
void check_keys(const json& obj, const std::string& path, KeyList allowed);
/// The member `key` of an object, or nullptr when absent.
const json* member(const json& obj, const char* key);
const json& required_member(const json& obj, const std::string& path, const char* key, const std::string& why = "");
double read_number(const json& j, const std::string& path);
double read_positive(const json& j, const std::string& path);
int read_int(const json& j, const std::string& path);
int read_node(const json& j, const std::string& path, int num_nodes);
std::string read_string(const json& j, const std::string& path);
bool read_bool(const json& j, const std::string& path);
Eigen::Vector2d read_vec2(const json& j, const std::string& path);
std::vector<Eigen::Vector2d> read_vec2_list(const json& j, const std::string& path);
/// A range [lo, hi] of one control; null stands for an infinite end ([0, null] is [0, ∞)).
Range read_range(const json& j, const std::string& path);

// Selections.
/// The mesh with its groups, as the readers see it.
struct Body {
  const Mesh& mesh;
  const std::vector<MeshGroup>& groups;
  int num_nodes() const { return mesh.num_nodes(); }
};
std::vector<int> read_node_list(const json& j, const std::string& path, int num_nodes);
/// The selection key present in `obj` ("group", "box", "circle", "polygon", "boundary"; "" when
/// none); more than one is an error.
std::string selection_key(const json& obj, const std::string& path);
/// The groups named by the string `j` (several when Gmsh has one name in several dimensions).
std::vector<const MeshGroup*> find_groups(const json& j, const std::string& path, const Body& body);
/// The nodes chosen by the selection key `key` of `obj`, sorted, never empty.
std::vector<int> read_selection(const json& obj, const std::string& path, const std::string& key, const Body& body);
/// "nodes": [i, …] or one selection key: a node set (`what` names it in messages).
std::vector<int> read_node_set(const json& obj, const std::string& path, const Body& body, const char* what);
/// A body point: {"node": i}, {"point": [x, y]}, {"nodes", "weights"}, or a selection of one node.
Feature read_feature(const json& j, const std::string& path, const Body& body);
Feature node_feature(int i);
/// The rest-space point p with the barycentric weights of the triangle holding it.
Feature point_feature(const Eigen::Vector2d& p, const Mesh& mesh, const std::string& path);
double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b);

// Writing.
ordered_json vec2_json(const Eigen::Vector2d& v);
ordered_json range_json(const Range& r);        ///< [lo, hi] with null for an infinite end
ordered_json point_json(const Feature& f);      ///< {"nodes": [a, b, c], "weights": [w0, w1, w2]}

} // namespace softmanip::scene_parse

// Validation helpers shared by validate_scene (scene.cpp) and the actuator kinds' validate.
namespace softmanip::detail {
std::string index_path(const std::string& base, size_t i); ///< base + "/" + i
std::string format_number(double v);                        ///< shortest text that reads back to v
void validate_range(const Range& r, const std::string& path);
void require_positive(double v, const std::string& path);
void require_finite(const Eigen::Ref<const Eigen::VectorXd>& v, const std::string& path);
void require_node(int i, int num_nodes, const std::string& path);
double bbox_diagonal_squared(const Mesh& mesh); ///< squared diagonal of the rest bounding box
} // namespace softmanip::detail
