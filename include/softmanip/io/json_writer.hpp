#pragma once
/// @file io/json_writer.hpp
/// JSON text written member by member, without building a JSON tree: the big arrays of a result
/// (positions, cell fields) go straight to the output, the small members through nlohmann::json.
/// The layout is json_text's: two spaces per level, arrays of plain values on one line, numbers
/// at full (round-trip) precision. Used by the output writers (io/writers.hpp) and the CLI's
/// streamed outputs.

#include "softmanip/energy/fields.hpp"

#include <Eigen/Core>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace softmanip::io {

/// Where a writer's bytes go: a file being staged (AtomicFile, io/writers.hpp), the CLI's staged
/// outputs, or a string (StringSink). write() throws on an I/O error.
class Sink {
public:
  virtual ~Sink() = default;
  virtual void write(const char* data, std::size_t size) = 0;
  void write(std::string_view text) { write(text.data(), text.size()); }
};

/// A Sink that appends to a string (tests, small documents).
class StringSink : public Sink {
public:
  using Sink::write;
  void write(const char* data, std::size_t size) override { text.append(data, size); }
  std::string text;
};

/// Longest text write_json_number produces ("-2.2250738585072014e-308" is 24 characters).
constexpr std::size_t kJsonNumberChars = 32;

/// Writes the shortest decimal text that reads back as exactly `v` (std::to_chars, round trip
/// guaranteed by the standard) at `out`, with ".0" appended when that text is an integer
/// ("3" → "3.0", "-0" → "-0.0"), so every reader sees a floating-point number, as nlohmann::json
/// writes them; non-finite values become `null` (JSON has no inf or NaN). Needs
/// kJsonNumberChars bytes at `out`; returns the end of the text.
char* write_json_number(char* out, double v);
/// Appends write_json_number's text of `v` to `text`.
void append_json_number(std::string& text, double v);

/// Pretty-printed JSON with arrays of plain values on one line ("[0.5, 0.25]"), so positions stay
/// one node per line; numbers at full (round-trip) precision; invalid UTF-8 replaced.
std::string json_text(const nlohmann::ordered_json& j);
/// json_text of a value nested `indent` spaces deep (no trailing newline), so a streamed document
/// reads exactly as json_text of the whole would.
std::string json_text_at(const nlohmann::ordered_json& j, int indent);

/// Positions as [[x, y], …] (one pair per node).
nlohmann::ordered_json positions_to_json(const Eigen::VectorXd& x);
nlohmann::ordered_json vector_to_json(const Eigen::VectorXd& v);

/// A JSON object written member by member to a Sink in json_text's layout, so that a document
/// streamed through it reads exactly as json_text of the same tree would.
class JsonObjectWriter {
public:
  /// Opens the object ("{") at nesting depth `indent` (spaces).
  JsonObjectWriter(Sink& w, int indent = 0);
  /// Continues an object whose brace and first members were written by other means.
  enum Continuing { continuing };
  JsonObjectWriter(Sink& w, int indent, Continuing) : w_(w), indent_(indent), first_(false) {}
  /// Writes member `key`'s separator, indentation and key; the caller then writes its value at
  /// depth indent() (write_positions_json(w, x, o.indent()), …).
  Sink& key(const std::string& key);
  /// A member whose value is a (small) JSON value, written by json_text_at.
  void member(const std::string& key, const nlohmann::ordered_json& value);
  /// The depth of the members' values.
  int indent() const { return indent_ + 2; }
  /// Closes the object ("\n}", or "{}" when it has no member).
  void close();

private:
  Sink& w_;
  int indent_;
  bool first_ = true;
};

/// Positions as [[x, y], …] (one pair per line) at depth `indent`, numbers by write_json_number.
void write_positions_json(Sink& w, const Eigen::VectorXd& x, int indent);
/// [v0, v1, …] on one line; non-finite entries are null.
void write_numbers_json(Sink& w, const double* v, std::size_t n);
inline void write_numbers_json(Sink& w, const Eigen::VectorXd& v) {
  write_numbers_json(w, v.data(), static_cast<std::size_t>(v.size()));
}

/// The cell field names a JSON result may carry: the scalar fields (softmanip/energy/fields.hpp),
/// "cauchy_stress" and "all".
std::vector<std::string> json_field_names();
/// {"energy_density": [per triangle], "cauchy_stress": [[9 numbers row-major] per triangle], …} of
/// the requested names; non-finite values (inverted triangles) are null.
nlohmann::ordered_json fields_to_json(const CellFields& fields, const std::vector<std::string>& names);
/// fields_to_json's object written straight to `w` at depth `indent` (no JSON tree).
void write_fields_json(Sink& w, const CellFields& fields, const std::vector<std::string>& names, int indent);

} // namespace softmanip::io
