// softmanip's MSH reader (src/io/msh_reader.hpp): a cursor over the file's bytes that checks every
// count, tag and number before using it, and the import of a Gmsh-numbered model.
//
// Layout read (Gmsh's "MSH file format" documentation, versions 2.2 and 4.1):
//   $MeshFormat        version file-type data-size [binary: int 1, the byte order]
//   $PhysicalNames     n, then n lines `dim tag "name"` (ASCII in binary files too)
//   $Entities (4.1)    counts of points, curves, surfaces, volumes; each entity's tag, bounding box,
//                      physical tags and (curves and up) bounding entities
//   $Nodes             4.1: blocks (entity dim, tag, parametric, n) of n tags then n coordinates;
//                      2.2: n lines `tag x y z`
//   $Elements          4.1: blocks (entity dim, tag, type, n) of n `tag node…`;
//                      2.2: n lines `tag type ntags tag… node…` (physical tag first, then elementary)
// Any other section is skipped up to its $End marker.

#include "io/msh_reader.hpp"
#include "softmanip/core/scene.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numeric>
#include <set>

namespace softmanip::msh {

namespace {

struct TypeInfo {
  int type, nodes, dim;
  const char* name;
};

// Gmsh's element types with a fixed node count (as libgmsh 4.8's getElementProperties lists them).
constexpr TypeInfo kTypes[] = {
    {1, 2, 1, "Line 2"}, {2, 3, 2, "Triangle 3"}, {3, 4, 2, "Quadrilateral 4"}, {4, 4, 3, "Tetrahedron 4"},
    {5, 8, 3, "Hexahedron 8"}, {6, 6, 3, "Prism 6"}, {7, 5, 3, "Pyramid 5"}, {8, 3, 1, "Line 3"},
    {9, 6, 2, "Triangle 6"}, {10, 9, 2, "Quadrilateral 9"}, {11, 10, 3, "Tetrahedron 10"},
    {12, 27, 3, "Hexahedron 27"}, {13, 18, 3, "Prism 18"}, {14, 14, 3, "Pyramid 14"}, {15, 1, 0, "Point"},
    {16, 8, 2, "Quadrilateral 8"}, {17, 20, 3, "Hexahedron 20"}, {18, 15, 3, "Prism 15"},
    {19, 13, 3, "Pyramid 13"}, {20, 9, 2, "Triangle 9"}, {21, 10, 2, "Triangle 10"}, {22, 12, 2, "Triangle 12"},
    {23, 15, 2, "Triangle 15"}, {24, 15, 2, "Triangle 15I"}, {25, 21, 2, "Triangle 21"}, {26, 4, 1, "Line 4"},
    {27, 5, 1, "Line 5"}, {28, 6, 1, "Line 6"}, {29, 20, 3, "Tetrahedron 20"}, {30, 35, 3, "Tetrahedron 35"},
    {31, 56, 3, "Tetrahedron 56"}, {32, 22, 3, "Tetrahedron 22"}, {33, 28, 3, "Tetrahedron 28"},
    {36, 16, 2, "Quadrilateral 16"}, {37, 25, 2, "Quadrilateral 25"}, {38, 36, 2, "Quadrilateral 36"},
    {39, 12, 2, "Quadrilateral 12"}, {40, 16, 2, "Quadrilateral 16I"}, {41, 20, 2, "Quadrilateral 20"},
    {42, 28, 2, "Triangle 28"}, {43, 36, 2, "Triangle 36"}, {44, 45, 2, "Triangle 45"},
    {45, 55, 2, "Triangle 55"}, {46, 66, 2, "Triangle 66"}, {47, 49, 2, "Quadrilateral 49"},
    {48, 64, 2, "Quadrilateral 64"}, {49, 81, 2, "Quadrilateral 81"}, {50, 100, 2, "Quadrilateral 100"},
    {51, 121, 2, "Quadrilateral 121"}, {52, 18, 2, "Triangle 18"}, {53, 21, 2, "Triangle 21I"},
    {54, 24, 2, "Triangle 24"}, {55, 27, 2, "Triangle 27"}, {56, 30, 2, "Triangle 30"},
    {57, 24, 2, "Quadrilateral 24"}, {58, 28, 2, "Quadrilateral 28"}, {59, 32, 2, "Quadrilateral 32"},
    {60, 36, 2, "Quadrilateral 36I"}, {61, 40, 2, "Quadrilateral 40"}, {62, 7, 1, "Line 7"},
    {63, 8, 1, "Line 8"}, {64, 9, 1, "Line 9"}, {65, 10, 1, "Line 10"}, {66, 11, 1, "Line 11"},
    {71, 84, 3, "Tetrahedron 84"}, {72, 120, 3, "Tetrahedron 120"}, {73, 165, 3, "Tetrahedron 165"},
    {74, 220, 3, "Tetrahedron 220"}, {75, 286, 3, "Tetrahedron 286"}, {79, 34, 3, "Tetrahedron 34"},
    {80, 40, 3, "Tetrahedron 40"}, {81, 46, 3, "Tetrahedron 46"}, {82, 52, 3, "Tetrahedron 52"},
    {83, 58, 3, "Tetrahedron 58"}, {84, 1, 1, "Line 1"}, {85, 1, 2, "Triangle 1"},
    {86, 1, 2, "Quadrilateral 1"}, {87, 1, 3, "Tetrahedron 1"}, {88, 1, 3, "Hexahedron 1"},
    {89, 1, 3, "Prism 1"}, {92, 64, 3, "Hexahedron 64"}, {93, 125, 3, "Hexahedron 125"},
    {94, 216, 3, "Hexahedron 216"}, {95, 343, 3, "Hexahedron 343"}, {96, 512, 3, "Hexahedron 512"},
    {97, 729, 3, "Hexahedron 729"}, {98, 1000, 3, "Hexahedron 1000"}, {99, 32, 3, "Hexahedron 32"},
    {100, 44, 3, "Hexahedron 44"}, {101, 56, 3, "Hexahedron 56"}, {102, 68, 3, "Hexahedron 68"},
    {103, 80, 3, "Hexahedron 80"}, {104, 92, 3, "Hexahedron 92"}, {105, 104, 3, "Hexahedron 104"},
    {118, 30, 3, "Pyramid 30"}, {119, 55, 3, "Pyramid 55"}, {120, 91, 3, "Pyramid 91"},
    {121, 140, 3, "Pyramid 140"}, {122, 204, 3, "Pyramid 204"}, {123, 285, 3, "Pyramid 285"},
    {124, 385, 3, "Pyramid 385"}, {125, 21, 3, "Pyramid 21"}, {126, 29, 3, "Pyramid 29"},
    {127, 37, 3, "Pyramid 37"}, {128, 45, 3, "Pyramid 45"}, {129, 53, 3, "Pyramid 53"},
    {130, 61, 3, "Pyramid 61"}, {131, 69, 3, "Pyramid 69"}, {132, 1, 3, "Pyramid 1"},
    {137, 16, 3, "Tetrahedron 16"},
};

const TypeInfo* type_info(int type) {
  for (const TypeInfo& t : kTypes)
    if (t.type == type) return &t;
  return nullptr;
}

constexpr std::uint64_t kMaxTag2 = std::numeric_limits<std::int32_t>::max(); // MSH 2.2 tags are C ints
constexpr std::uint64_t kMaxTag4 = std::numeric_limits<std::int64_t>::max(); // MSH 4.1 node and element tags: size_t
constexpr std::uint64_t kMaxInt = std::numeric_limits<std::int32_t>::max();  // entity and physical tags: C ints
constexpr double kMaxCoordinate = 1e150; // the scene's limit for numbers (docs/scene-format.md)

bool is_space(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\v' || c == '\f'; }

/// Text from the file for a message: cut to 40 bytes, each byte that is not printable ASCII shown
/// as '?' (a message must be valid UTF-8: it reaches terminals, JSON and Python strings).
std::string printable(std::string_view t) {
  std::string s(t.substr(0, 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return t.size() > 40 ? s + "…" : s;
}
std::string quoted(std::string_view t) { return "\"" + printable(t) + "\""; }

/// Valid UTF-8 without control characters (a group name goes into JSON and onto terminals).
bool printable_utf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      if (c < 0x20 || c == 0x7f) return false;
      ++i;
      continue;
    }
    std::size_t n = 0; // continuation bytes
    std::uint32_t cp = 0;
    if (c >= 0xc2 && c <= 0xdf) n = 1, cp = c & 0x1fu;
    else if (c >= 0xe0 && c <= 0xef) n = 2, cp = c & 0x0fu;
    else if (c >= 0xf0 && c <= 0xf4) n = 3, cp = c & 0x07u;
    else return false;
    if (s.size() - i <= n) return false;
    for (std::size_t k = 1; k <= n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3fu);
    }
    const std::uint32_t min = n == 1 ? 0x80 : n == 2 ? 0x800 : 0x10000;
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
    i += n + 1;
  }
  return true;
}

class Parser {
public:
  Parser(std::string_view data, const std::string& file) : d_(data), file_(file) {}

  Model run() {
    section_ = "$MeshFormat";
    skip_space();
    if (d_.compare(pos_, 11, "$MeshFormat") != 0 || (pos_ + 11 < d_.size() && !is_space(d_[pos_ + 11])))
      throw InputError(file_, "not a Gmsh MSH file (it does not start with $MeshFormat)");
    token("$MeshFormat");
    read_format();
    for (;;) {
      skip_space();
      if (pos_ >= d_.size()) break;
      const std::string_view name = token("a section");
      section_ = "the file";
      if (name[0] != '$') fail("expected a section (a line starting with $), found " + quoted(name));
      if (name.size() > 64) fail("the section name " + quoted(name) + " is too long");
      section_ = printable(name);
      if (name.substr(0, 4) == "$End") fail(section_ + " ends a section that was not begun");
      if (name == "$MeshFormat") fail("a second $MeshFormat section");
      if (name == "$PhysicalNames") {
        once(have_names_);
        read_physical_names();
      } else if (name == "$Entities" && v4_) {
        once(have_entities_);
        if (have_nodes_) fail("$Entities comes after $Nodes (Gmsh writes it before)");
        if (binary_) skip_to_binary();
        read_entities();
      } else if (name == "$Nodes") {
        once(have_nodes_);
        if (binary_ && v4_) skip_to_binary();
        v4_ ? read_nodes4() : read_nodes2();
        sort_nodes();
      } else if (name == "$Elements") {
        once(have_elements_);
        if (!have_nodes_) fail("$Elements comes before $Nodes (the elements' nodes must be defined first)");
        if (binary_ && v4_) skip_to_binary();
        v4_ ? read_elements4() : read_elements2();
        finish_elements();
      } else if (name == "$ParametricNodes" || name == "$NOD" || name == "$ELM") {
        fail("softmanip does not read " + section_ + " sections (MSH 1, or MSH 2 with Mesh.SaveParametric): save the "
             "mesh as MSH 4.1 or 2.2 without parametric coordinates");
      } else {
        skip_section(name);
      }
    }
    return std::move(m_);
  }

private:
  std::string_view d_;
  const std::string& file_;
  std::size_t pos_ = 0, line_ = 1;         // the cursor, and its line in ASCII files
  std::size_t tok_pos_ = 0, tok_line_ = 1; // where the item being read begins
  std::string section_;
  bool v4_ = false, binary_ = false;
  bool have_names_ = false, have_entities_ = false, have_nodes_ = false, have_elements_ = false;
  Model m_;
  std::set<std::pair<int, int>> entities_;    // (dim, tag) declared by $Entities or a node block (4.1)
  std::vector<std::uint64_t> node_at_;        // where each node was read (line or byte), in file order
  std::vector<std::uint64_t> element_at_;     // where each element was read
  std::map<std::pair<int, int>, std::set<int>> physicals2_; // MSH 2.2: the physical tags its elements give an entity

  // ---- messages ---------------------------------------------------------------------------

  std::uint64_t here() const { return binary_ ? tok_pos_ : tok_line_; }
  std::string at(std::uint64_t where) const {
    return (binary_ ? "byte " : "line ") + std::to_string(where);
  }
  [[noreturn]] void fail_at(std::uint64_t where, const std::string& problem) const {
    throw InputError(file_, section_ + ", " + at(where) + ": " + problem);
  }
  [[noreturn]] void fail(const std::string& problem) const { fail_at(here(), problem); }
  [[noreturn]] void fail_end(const std::string& expected) const {
    throw InputError(file_, section_ + ", " + at(binary_ ? pos_ : line_) + ": the file ends where " + expected +
                                " should be (it is truncated, or a count in the section is wrong)");
  }
  std::size_t remaining() const { return d_.size() - pos_; }
  /// A count from a header: what the rest of the file can hold at `bytes` bytes each at least.
  void check_count(std::uint64_t count, std::uint64_t bytes, const char* items) const {
    if (count > remaining() / bytes)
      fail("the header claims " + std::to_string(count) + " " + items + ", but only " + std::to_string(remaining()) +
           " bytes of the " + std::to_string(d_.size()) + "-byte file remain (at least " + std::to_string(bytes) +
           " bytes each)");
  }
  void once(bool& seen) const {
    if (seen) fail("a second " + section_ + " section");
    seen = true;
  }

  // ---- ASCII ------------------------------------------------------------------------------

  void skip_space() {
    while (pos_ < d_.size() && is_space(d_[pos_])) {
      if (d_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view token(const std::string& expected) {
    skip_space();
    tok_pos_ = pos_;
    tok_line_ = line_;
    if (pos_ >= d_.size()) fail_end(expected);
    const std::size_t start = pos_;
    while (pos_ < d_.size() && !is_space(d_[pos_])) ++pos_;
    return d_.substr(start, pos_ - start);
  }
  static std::string_view unsigned_digits(std::string_view t) {
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    return t;
  }
  std::uint64_t uint_token(const char* what, std::uint64_t lo, std::uint64_t hi) {
    const std::string_view t = token(what), s = unsigned_digits(t);
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size() || v < lo || v > hi)
      fail(std::string(what) + " " + quoted(t) + " is not an integer from " + std::to_string(lo) + " to " +
           std::to_string(hi));
    return v;
  }
  std::int64_t int_token(const char* what, std::int64_t lo, std::int64_t hi) {
    const std::string_view t = token(what), s = unsigned_digits(t);
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size() || v < lo || v > hi)
      fail(std::string(what) + " " + quoted(t) + " is not an integer from " + std::to_string(lo) + " to " +
           std::to_string(hi));
    return v;
  }
  double real_token(const char* what) {
    const std::string_view t = token(what), s = unsigned_digits(t);
    double v = 0.0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::general);
    if (ec == std::errc::result_out_of_range && end == s.data() + s.size()) {
      // Beyond double's range, or below its smallest subnormal: strtod says which.
      const std::string copy(s);
      v = std::strtod(copy.c_str(), nullptr);
      if (std::isinf(v)) fail(std::string(what) + " " + quoted(t) + " is beyond the range of doubles");
      return v;
    }
    if (s.empty() || ec != std::errc() || end != s.data() + s.size())
      fail(std::string(what) + " " + quoted(t) + " is not a number");
    return v;
  }
  /// `$EndX` after a section's items.
  void end_marker(const std::string& name) {
    const std::string_view t = token(name);
    if (t != name)
      fail("expected " + name + ", found " + quoted(t) + " (the section holds more items than its header counts, "
                                                         "or it is corrupted)");
  }
  /// In a binary file, the data begin after the newline that ends a count's line.
  void skip_to_binary() {
    while (pos_ < d_.size() && (d_[pos_] == ' ' || d_[pos_] == '\t' || d_[pos_] == '\r')) ++pos_;
    tok_pos_ = pos_;
    if (pos_ >= d_.size()) fail_end("binary data");
    if (d_[pos_] != '\n') fail("expected the end of the line before the binary data");
    ++pos_;
  }

  // ---- binary -----------------------------------------------------------------------------

  template <class T> T bin(const char* what) {
    tok_pos_ = pos_;
    if (remaining() < sizeof(T)) fail_end(what);
    T v;
    std::memcpy(&v, d_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::uint64_t bin_size(const char* what, std::uint64_t lo, std::uint64_t hi) {
    const std::uint64_t v = bin<std::uint64_t>(what);
    if (v < lo || v > hi)
      fail(std::string(what) + " " + std::to_string(v) + " is not from " + std::to_string(lo) + " to " +
           std::to_string(hi));
    return v;
  }
  std::int64_t bin_int(const char* what, std::int64_t lo, std::int64_t hi) {
    const std::int32_t v = bin<std::int32_t>(what);
    if (v < lo || v > hi)
      fail(std::string(what) + " " + std::to_string(v) + " is not from " + std::to_string(lo) + " to " +
           std::to_string(hi));
    return v;
  }

  // ---- either encoding --------------------------------------------------------------------

  /// An unsigned count or tag: a size_t in 4.1 binary files, an int in 2.2 binary files.
  std::uint64_t count(const char* what, std::uint64_t lo = 0, std::uint64_t hi = kMaxTag4) {
    if (!binary_) return uint_token(what, lo, hi);
    return v4_ ? bin_size(what, lo, hi) : static_cast<std::uint64_t>(bin_int(what, static_cast<std::int64_t>(lo),
                                                                             static_cast<std::int64_t>(hi)));
  }
  /// A C int (entity and physical tags, dimensions, types, flags).
  int small(const char* what, std::int64_t lo, std::int64_t hi) {
    return static_cast<int>(binary_ ? bin_int(what, lo, hi) : int_token(what, lo, hi));
  }
  double real(const char* what) { return binary_ ? bin<double>(what) : real_token(what); }
  double coordinate(const char* what, std::uint64_t node) {
    const double v = real(what);
    if (!(std::abs(v) <= kMaxCoordinate)) {
      char text[32];
      std::snprintf(text, sizeof text, "%.6g", v);
      fail(std::string(what) + " of node " + std::to_string(node) + ", " + text +
           ", is not a finite number within ±1e150");
    }
    return v;
  }

  // ---- sections ---------------------------------------------------------------------------

  void read_format() {
    const std::string_view version = token("the format version");
    if (version == "4.1")
      v4_ = true;
    else if (!(version == "2.2" || version == "2.1" || version == "2" || version == "2.0"))
      fail("format version " + quoted(version) +
           ": softmanip reads MSH 2.2 and 4.1 (in Gmsh, save with Mesh.MshFileVersion = 4.1 or 2.2)");
    const int type = static_cast<int>(uint_token("the file type", 0, 1));
    const std::uint64_t data_size = uint_token("the data size", 0, 1024);
    if (type == 1) {
      if (data_size != 8)
        fail("data size " + std::to_string(data_size) + ": softmanip reads binary files of 8-byte " +
             (v4_ ? "size_t" : "double") + " only");
      tok_pos_ = pos_;
      if (pos_ >= d_.size() || d_[pos_] != '\n') fail("expected a newline and the int 1 after the data size");
      ++pos_;
      binary_ = true;
      const std::int32_t one = bin<std::int32_t>("the int 1 that gives the byte order");
      if (one == 0x01000000)
        fail("the binary data have the other byte order (the int 1 after $MeshFormat reads 16777216 here): "
             "softmanip reads binary files of its own machine's byte order only; save the mesh as ASCII "
             "(Mesh.Binary = 0)");
      if (one != 1) fail("expected the int 1 that gives the byte order, found " + std::to_string(one));
    }
    end_marker("$EndMeshFormat");
  }

  void read_physical_names() {
    const std::uint64_t n = uint_token("the number of names", 0, kMaxTag4);
    check_count(n, 7, "physical names");
    for (std::uint64_t k = 0; k < n; ++k) {
      const int dim = static_cast<int>(int_token("the dimension", 0, 3));
      const int tag = static_cast<int>(int_token("the physical tag", 1, kMaxInt));
      while (pos_ < d_.size() && (d_[pos_] == ' ' || d_[pos_] == '\t')) ++pos_;
      tok_pos_ = pos_;
      if (pos_ >= d_.size() || d_[pos_] != '"') fail("expected the name of physical group " + std::to_string(tag) +
                                                     " in double quotes");
      const std::size_t end = d_.find_first_of("\"\n", pos_ + 1);
      if (end == std::string_view::npos || d_[end] != '"')
        fail("the name of physical group " + std::to_string(tag) + " has no closing quote on its line");
      const std::string_view name = d_.substr(pos_ + 1, end - pos_ - 1);
      if (!printable_utf8(name))
        fail("the name of physical group " + std::to_string(tag) + " is not printable UTF-8 text");
      pos_ = end + 1;
      if (!m_.names.emplace(std::pair{dim, tag}, std::string(name)).second)
        fail("physical group " + std::to_string(tag) + " of dimension " + std::to_string(dim) + " is named twice");
    }
    end_marker("$EndPhysicalNames");
  }

  void read_entities() {
    std::array<std::uint64_t, 4> n{};
    const std::uint64_t each[4] = {binary_ ? 36u : 10u, binary_ ? 68u : 18u, binary_ ? 68u : 18u, binary_ ? 68u : 18u};
    for (int dim = 0; dim < 4; ++dim) {
      n[dim] = count("the number of entities");
      check_count(n[dim], each[dim], "entities");
    }
    for (int dim = 0; dim < 4; ++dim)
      for (std::uint64_t k = 0; k < n[dim]; ++k) {
        const int tag = small("the entity tag", 1, kMaxInt);
        if (!entities_.insert({dim, tag}).second)
          fail("entity " + std::to_string(tag) + " of dimension " + std::to_string(dim) + " is defined twice");
        for (int c = 0; c < (dim == 0 ? 3 : 6); ++c) real("the bounding box coordinate");
        const std::uint64_t np = count("the number of physical tags");
        check_count(np, binary_ ? 4 : 2, "physical tags");
        std::vector<int>& phys = m_.physicals[{dim, tag}];
        for (std::uint64_t p = 0; p < np; ++p) phys.push_back(small("the physical tag", 1, kMaxInt));
        std::sort(phys.begin(), phys.end());
        phys.erase(std::unique(phys.begin(), phys.end()), phys.end());
        if (dim > 0) {
          const std::uint64_t nb = count("the number of bounding entities");
          check_count(nb, binary_ ? 4 : 2, "bounding entities");
          for (std::uint64_t b = 0; b < nb; ++b)
            small("the bounding entity tag", std::numeric_limits<std::int32_t>::min(), kMaxInt);
        }
      }
    end_marker("$EndEntities");
  }

  void add_node(std::uint64_t tag) {
    m_.node_tags.push_back(tag);
    node_at_.push_back(here());
  }

  void read_nodes4() {
    const std::uint64_t blocks = count("the number of node blocks"), total = count("the number of nodes");
    count("the smallest node tag");
    count("the largest node tag");
    check_count(blocks, binary_ ? 20 : 8, "node blocks");
    check_count(total, binary_ ? 32 : 8, "nodes");
    m_.node_tags.reserve(total);
    node_at_.reserve(total);
    m_.coords.reserve(3 * total);
    std::uint64_t read = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) {
      const int dim = small("the entity dimension", 0, 3);
      const int entity = small("the entity tag", 1, kMaxInt);
      const int parametric = small("the parametric flag", 0, 1);
      const std::uint64_t n = count("the number of nodes in the block");
      if (n > total - read)
        fail("the blocks hold more nodes than the " + std::to_string(total) + " of the section's header");
      const std::uint64_t per = 3 + static_cast<std::uint64_t>(parametric ? dim : 0);
      check_count(n, binary_ ? 8 * (1 + per) : 2 + 2 * per, "nodes");
      entities_.insert({dim, entity});
      const std::size_t first = m_.node_tags.size();
      for (std::uint64_t k = 0; k < n; ++k) add_node(count("the node tag", 1, kMaxTag4));
      for (std::uint64_t k = 0; k < n; ++k) {
        const std::uint64_t tag = m_.node_tags[first + k];
        m_.coords.push_back(coordinate("the x coordinate", tag));
        m_.coords.push_back(coordinate("the y coordinate", tag));
        m_.coords.push_back(coordinate("the z coordinate", tag));
        for (std::uint64_t p = 3; p < per; ++p) real("the parametric coordinate");
      }
      read += n;
    }
    if (read != total)
      fail("the blocks hold " + std::to_string(read) + " nodes, the section's header " + std::to_string(total));
    end_marker("$EndNodes");
  }

  void read_nodes2() {
    const std::uint64_t n = uint_token("the number of nodes", 0, kMaxTag4);
    check_count(n, binary_ ? 28 : 8, "nodes");
    if (binary_) skip_to_binary();
    m_.node_tags.reserve(n);
    node_at_.reserve(n);
    m_.coords.reserve(3 * n);
    for (std::uint64_t k = 0; k < n; ++k) {
      const std::uint64_t tag = count("the node tag", 1, kMaxTag2);
      add_node(tag);
      m_.coords.push_back(coordinate("the x coordinate", tag));
      m_.coords.push_back(coordinate("the y coordinate", tag));
      m_.coords.push_back(coordinate("the z coordinate", tag));
    }
    end_marker("$EndNodes");
  }

  /// Sorts the nodes by tag (Gmsh writes them sorted: then nothing moves); a repeated tag is an error.
  void sort_nodes() {
    const auto& tags = m_.node_tags;
    bool sorted = true;
    for (std::size_t k = 1; k < tags.size() && sorted; ++k) sorted = tags[k - 1] < tags[k];
    if (!sorted) {
      std::vector<std::size_t> order(tags.size());
      std::iota(order.begin(), order.end(), std::size_t{0});
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return tags[a] < tags[b]; });
      for (std::size_t k = 1; k < order.size(); ++k)
        if (tags[order[k - 1]] == tags[order[k]])
          fail_at(node_at_[order[k]], "node tag " + std::to_string(tags[order[k]]) + " is defined twice (also at " +
                                          at(node_at_[order[k - 1]]) + ")");
      std::vector<std::uint64_t> t(tags.size());
      std::vector<double> c(m_.coords.size());
      for (std::size_t k = 0; k < order.size(); ++k) {
        t[k] = tags[order[k]];
        std::copy_n(&m_.coords[3 * order[k]], 3, &c[3 * k]);
      }
      m_.node_tags = std::move(t);
      m_.coords = std::move(c);
    }
    node_at_ = {};
  }

  bool node_defined(std::uint64_t tag) const {
    return std::binary_search(m_.node_tags.begin(), m_.node_tags.end(), tag);
  }

  /// One element's tag and nodes (after its header), checked and stored.
  void read_element(int type, int nodes, int dim, int entity, std::uint64_t max_tag, std::uint64_t tag,
                    std::uint64_t where) {
    Element e;
    e.tag = tag;
    e.type = type;
    e.dim = dim;
    e.entity = entity;
    e.first = m_.element_nodes.size();
    for (int k = 0; k < nodes; ++k) {
      const std::uint64_t node = count("the node tag", 1, max_tag);
      if (!node_defined(node))
        fail("element " + std::to_string(tag) + " refers to node " + std::to_string(node) +
             ", which $Nodes does not define");
      m_.element_nodes.push_back(node);
    }
    m_.elements.push_back(e);
    element_at_.push_back(where);
  }

  const TypeInfo& element_type(int type) const {
    const TypeInfo* info = type_info(type);
    if (!info)
      fail("element type " + std::to_string(type) +
           " is not one softmanip reads (a Gmsh type with a fixed number of nodes)");
    return *info;
  }

  void read_elements4() {
    const std::uint64_t blocks = count("the number of element blocks"), total = count("the number of elements");
    count("the smallest element tag");
    count("the largest element tag");
    check_count(blocks, binary_ ? 20 : 8, "element blocks");
    check_count(total, binary_ ? 16 : 4, "elements");
    m_.elements.reserve(total);
    element_at_.reserve(total);
    std::uint64_t read = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) {
      const int dim = small("the entity dimension", 0, 3);
      const int entity = small("the entity tag", 1, kMaxInt);
      const TypeInfo& info = element_type(small("the element type", 1, kMaxInt));
      const std::uint64_t n = count("the number of elements in the block");
      if (n > total - read)
        fail("the blocks hold more elements than the " + std::to_string(total) + " of the section's header");
      check_count(n, (binary_ ? 8 : 2) * (1 + static_cast<std::uint64_t>(info.nodes)), "elements");
      if (info.dim != dim)
        fail(element_type_name(info.type) + " elements are " + std::to_string(info.dim) +
             "-dimensional, but their block's entity has dimension " + std::to_string(dim));
      if (!entities_.count({dim, entity}))
        fail("the block's entity (dimension " + std::to_string(dim) + ", tag " + std::to_string(entity) +
             ") is not defined in $Entities or $Nodes");
      m_.element_nodes.reserve(m_.element_nodes.size() + n * static_cast<std::uint64_t>(info.nodes));
      for (std::uint64_t k = 0; k < n; ++k) {
        const std::uint64_t tag = count("the element tag", 1, kMaxTag4);
        read_element(info.type, info.nodes, dim, entity, kMaxTag4, tag, here());
      }
      read += n;
    }
    if (read != total)
      fail("the blocks hold " + std::to_string(read) + " elements, the section's header " + std::to_string(total));
    end_marker("$EndElements");
  }

  /// An MSH 2.2 element's tags: the first is its physical group (0: none), the second its
  /// elementary entity; any further ones (partitions) are not used.
  void element_tags2(std::uint64_t ntags, int dim, int& entity) {
    int physical = 0;
    entity = 0;
    for (std::uint64_t k = 0; k < ntags; ++k) {
      if (k == 0) physical = small("the physical tag", 0, kMaxInt);
      else if (k == 1) entity = small("the elementary tag", 0, kMaxInt);
      else small("the partition tag", std::numeric_limits<std::int32_t>::min(), kMaxInt);
    }
    if (physical > 0) physicals2_[{dim, entity}].insert(physical);
  }

  void read_elements2() {
    const std::uint64_t total = uint_token("the number of elements", 0, kMaxTag4);
    check_count(total, 8, "elements");
    if (binary_) skip_to_binary();
    m_.elements.reserve(total);
    element_at_.reserve(total);
    std::uint64_t read = 0;
    while (read < total) {
      if (binary_) {
        // A header (type, count, number of tags) and `count` elements of that type.
        const TypeInfo& info = element_type(small("the element type", 1, kMaxInt));
        const std::uint64_t n = static_cast<std::uint64_t>(small("the number of elements that follow", 1, kMaxInt));
        const std::uint64_t ntags = static_cast<std::uint64_t>(small("the number of tags", 0, kMaxInt));
        if (n > total - read)
          fail("the element headers count more elements than the " + std::to_string(total) + " of the section's header");
        check_count(n, 4 * (1 + ntags + static_cast<std::uint64_t>(info.nodes)), "elements");
        for (std::uint64_t k = 0; k < n; ++k) {
          const std::uint64_t tag = count("the element tag", 1, kMaxTag2);
          const std::uint64_t where = here();
          int entity = 0;
          element_tags2(ntags, info.dim, entity);
          read_element(info.type, info.nodes, info.dim, entity, kMaxTag2, tag, where);
        }
        read += n;
      } else {
        const std::uint64_t tag = uint_token("the element tag", 1, kMaxTag2);
        const std::uint64_t where = here();
        const TypeInfo& info = element_type(small("the element type", 1, kMaxInt));
        const std::uint64_t ntags = uint_token("the number of tags", 0, kMaxInt);
        check_count(ntags, 2, "tags");
        int entity = 0;
        element_tags2(ntags, info.dim, entity);
        read_element(info.type, info.nodes, info.dim, entity, kMaxTag2, tag, where);
        ++read;
      }
    }
    end_marker("$EndElements");
    for (const auto& [entity, tags] : physicals2_) m_.physicals[entity].assign(tags.begin(), tags.end());
  }

  /// MSH 2.2 lists an element once per physical group of its entity (Gmsh numbers the copies
  /// apart): equal type, entity and nodes are one element, kept under its first tag. Then no two
  /// elements may share a tag.
  void finish_elements() {
    auto& els = m_.elements;
    const auto& nodes = m_.element_nodes;
    const auto same_nodes = [&](const Element& a, const Element& b) {
      return a.type == b.type && std::equal(&nodes[a.first], &nodes[a.first] + element_type_nodes(a.type), &nodes[b.first]);
    };
    std::vector<std::size_t> order(els.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    if (!v4_) {
      std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) {
        const Element &a = els[i], &b = els[j];
        if (a.type != b.type) return a.type < b.type;
        if (a.dim != b.dim) return a.dim < b.dim;
        if (a.entity != b.entity) return a.entity < b.entity;
        const int n = element_type_nodes(a.type);
        for (int k = 0; k < n; ++k)
          if (nodes[a.first + k] != nodes[b.first + k]) return nodes[a.first + k] < nodes[b.first + k];
        return a.tag != b.tag ? a.tag < b.tag : i < j;
      });
      std::vector<bool> keep(els.size(), true);
      for (std::size_t k = 1; k < order.size(); ++k) {
        const Element &a = els[order[k - 1]], &b = els[order[k]];
        if (a.dim == b.dim && a.entity == b.entity && same_nodes(a, b)) keep[order[k]] = false;
      }
      // Keep the first of equal ones: order's run is sorted by tag, so the first kept has the smallest tag.
      std::size_t w = 0;
      for (std::size_t k = 0; k < els.size(); ++k)
        if (keep[k]) {
          els[w] = els[k];
          element_at_[w] = element_at_[k];
          ++w;
        }
      els.resize(w);
      element_at_.resize(w);
      order.resize(w);
      std::iota(order.begin(), order.end(), std::size_t{0});
    }
    bool sorted = true;
    for (std::size_t k = 1; k < els.size() && sorted; ++k) sorted = els[k - 1].tag < els[k].tag;
    if (!sorted) {
      std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return els[i].tag < els[j].tag; });
      for (std::size_t k = 1; k < order.size(); ++k)
        if (els[order[k - 1]].tag == els[order[k]].tag) {
          const std::size_t first = std::min(order[k - 1], order[k]), second = std::max(order[k - 1], order[k]);
          fail_at(element_at_[second], "element tag " + std::to_string(els[second].tag) + " is used twice (also at " +
                                           at(element_at_[first]) + ")");
        }
    }
    element_at_ = {};
  }

  void skip_section(std::string_view name) {
    const std::string end = "$End" + std::string(name.substr(1));
    const std::size_t found = d_.find(end, pos_);
    if (found == std::string_view::npos) fail("the section never ends: " + printable(end) + " is missing");
    if (!binary_) line_ += static_cast<std::size_t>(std::count(d_.begin() + pos_, d_.begin() + found, '\n'));
    pos_ = found + end.size();
  }
};

} // namespace

int element_type_nodes(int type) {
  const TypeInfo* info = type_info(type);
  return info ? info->nodes : 0;
}

std::string element_type_name(int type) {
  const TypeInfo* info = type_info(type);
  return "type " + std::to_string(type) + (info ? std::string(" (") + info->name + ")" : "");
}

Model parse(std::string_view data, const std::string& file) { return Parser(data, file).run(); }

namespace {
std::string short_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}
} // namespace

ImportedMesh import(const Model& m, const std::string& where) {
  const auto& els = m.elements;
  const auto& en = m.element_nodes;
  std::vector<std::size_t> triangles;                                          // element indices
  std::map<std::pair<int, int>, std::vector<std::size_t>> of_entity;           // (dim, entity) → its kept elements
  std::map<int, std::size_t> ignored, all;                                     // element type → count
  for (std::size_t k = 0; k < els.size(); ++k) {
    const Element& e = els[k];
    ++all[e.type];
    if (e.type != 1 && e.type != 2 && e.type != 15) {
      ++ignored[e.type];
      continue;
    }
    if (e.type == 2) triangles.push_back(k);
    if (e.type == 1 && en[e.first] == en[e.first + 1])
      throw InputError(where, "line element " + std::to_string(e.tag) + " has both ends at node " +
                                  std::to_string(en[e.first]));
    of_entity[{e.dim, e.entity}].push_back(k);
  }

  ImportedMesh out;
  for (const auto& [type, n] : ignored) {
    out.ignored_elements += static_cast<int>(n);
    out.ignored_summary += (out.ignored_summary.empty() ? "" : ", ") + std::to_string(n) + " of " + element_type_name(type);
  }
  if (triangles.empty()) {
    std::string problem = "the mesh has no linear triangles (element type 2)", found;
    for (const auto& [type, n] : all)
      found += (found.empty() ? "" : ", ") + std::to_string(n) + " of " + element_type_name(type);
    problem += found.empty() ? "; it has no elements at all" : "; it has " + found;
    throw InputError(where, problem + ". softmanip needs a 2D mesh of first-order triangles (Mesh.ElementOrder = 1, "
                                      "no recombination); with physical groups defined, Gmsh saves only the elements "
                                      "of physical groups, so put the surface in one (Physical Surface)");
  }
  std::stable_sort(triangles.begin(), triangles.end(), [&](std::size_t a, std::size_t b) { return els[a].tag < els[b].tag; });

  // Compact renumbering: the nodes of triangles, in increasing tag.
  std::vector<std::uint64_t> used;
  used.reserve(3 * triangles.size());
  for (const std::size_t t : triangles) used.insert(used.end(), &en[els[t].first], &en[els[t].first] + 3);
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  const auto index_of = [&](std::uint64_t tag) {
    return static_cast<int>(std::lower_bound(used.begin(), used.end(), tag) - used.begin());
  };
  out.mesh.rest.resize(2 * static_cast<Eigen::Index>(used.size()));
  double z0 = 0.0, zmax_dev = 0.0;
  std::uint64_t z_tag = 0;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = Eigen::Vector2d::Constant(-INFINITY);
  for (std::size_t i = 0; i < used.size(); ++i) {
    const auto it = std::lower_bound(m.node_tags.begin(), m.node_tags.end(), used[i]);
    if (it == m.node_tags.end() || *it != used[i])
      throw InputError(where, "a triangle uses node tag " + std::to_string(used[i]) + ", which the file does not define");
    const double* p = &m.coords[3 * static_cast<std::size_t>(it - m.node_tags.begin())];
    node(out.mesh.rest, static_cast<int>(i)) = Eigen::Vector2d(p[0], p[1]);
    lo = lo.cwiseMin(Eigen::Vector2d(p[0], p[1]));
    hi = hi.cwiseMax(Eigen::Vector2d(p[0], p[1]));
    if (i == 0) z0 = p[2];
    if (std::abs(p[2] - z0) > zmax_dev) zmax_dev = std::abs(p[2] - z0), z_tag = used[i];
  }
  const double diag = (hi - lo).norm();
  for (const double v : out.mesh.rest)
    if (!std::isfinite(v)) throw InputError(where, "a node coordinate is not finite");
  if (zmax_dev > 1e-9 * std::max(diag, 1e-300))
    throw InputError(where, "the mesh is not planar: node tag " + std::to_string(z_tag) + " lies " +
                                short_number(zmax_dev) + " off the plane z = " + short_number(z0) +
                                " of the first node; softmanip meshes are 2D (x, y)");

  std::vector<int> triangle_of(els.size(), -1); // element index → triangle index
  const double min_area = 1e-14 * diag * diag;  // the tolerance of validate_scene
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Element& e = els[triangles[t]];
    std::array<int, 3> tri{index_of(en[e.first]), index_of(en[e.first + 1]), index_of(en[e.first + 2])};
    const double area = signed_area(out.mesh.rest, tri);
    const std::string which = "triangle " + std::to_string(t) + " (element tag " + std::to_string(e.tag) + ")";
    if (std::abs(area) <= min_area || !std::isfinite(area))
      throw InputError(where, which + " has zero area (" + short_number(area) + ")");
    if (area < 0) {
      std::swap(tri[1], tri[2]); // clockwise in the file: same triangle, counter-clockwise
      ++out.reoriented;
    }
    triangle_of[triangles[t]] = static_cast<int>(t);
    out.mesh.triangles.push_back(tri);
  }

  // Physical groups, by dimension then tag: each holds the elements of the entities that carry it.
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> groups; // (dim, physical) → entities
  for (const auto& [entity, tags] : m.physicals)
    if (entity.first <= 2)
      for (const int p : tags) groups[{entity.first, p}].push_back(entity);
  // Each group holds every element of its entities: many groups on entities with many elements
  // would multiply (a file of n elements, each on its own physical tag of one entity, gives n²).
  double members = 0.0;
  for (const auto& [key, entities] : groups)
    for (const auto& entity : entities)
      if (const auto it = of_entity.find(entity); it != of_entity.end()) members += static_cast<double>(it->second.size());
  const double max_members = 16.0 * static_cast<double>(els.size()) + 1e6;
  if (members > max_members)
    throw InputError(where, "the physical groups would hold " + short_number(members) + " elements in all (" +
                                std::to_string(groups.size()) + " groups on entities of " +
                                std::to_string(els.size()) + " elements); softmanip reads at most " +
                                short_number(max_members) + " (16 groups per element)");
  for (const auto& [key, entities] : groups) {
    const int dim = key.first, ptag = key.second;
    MeshGroup g;
    g.dim = dim;
    g.tag = ptag;
    const auto name = m.names.find(key);
    g.name = name != m.names.end() && !name->second.empty() ? name->second
                                                             : "dim" + std::to_string(dim) + "_tag" + std::to_string(ptag);
    const auto node_index = [&](std::uint64_t tag) {
      const auto it = std::lower_bound(used.begin(), used.end(), tag);
      if (it == used.end() || *it != tag)
        throw InputError(where, "physical group '" + g.name + "' (dimension " + std::to_string(dim) + ") uses node tag " +
                                    std::to_string(tag) + ", which no triangle uses");
      return static_cast<int>(it - used.begin());
    };
    std::vector<std::pair<std::uint64_t, std::array<int, 2>>> edges;
    std::vector<std::pair<std::uint64_t, int>> items; // (element tag, point node or triangle index)
    for (const auto& entity : entities) {
      const auto it = of_entity.find(entity);
      if (it == of_entity.end()) continue;
      for (const std::size_t k : it->second) {
        const Element& e = els[k];
        if (dim == 2 && e.type == 2) items.push_back({e.tag, triangle_of[k]});
        if (dim == 1 && e.type == 1) edges.push_back({e.tag, {node_index(en[e.first]), node_index(en[e.first + 1])}});
        if (dim == 0 && e.type == 15) items.push_back({e.tag, node_index(en[e.first])});
      }
    }
    std::sort(edges.begin(), edges.end());
    std::sort(items.begin(), items.end());
    for (const auto& e : edges) g.edges.push_back(e.second);
    for (const auto& item : items) (dim == 0 ? g.points : g.triangles).push_back(item.second);
    // A group of ignored elements only (say quadrangles) has nothing softmanip can select.
    if (!g.points.empty() || !g.edges.empty() || !g.triangles.empty()) out.groups.push_back(std::move(g));
  }
  return out;
}

} // namespace softmanip::msh
