// JSON text written member by member (see softmanip/io/json_writer.hpp): the shortest round-trip
// number text, json_text's layout, and the big arrays of a result (positions, cell fields) written
// straight to a Sink.

#include "softmanip/io/json_writer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>

namespace softmanip::io {

using nlohmann::json;
using nlohmann::ordered_json;

char* write_json_number(char* out, double v) {
  if (!std::isfinite(v)) {
    std::memcpy(out, "null", 4);
    return out + 4;
  }
  // Shortest representation (no format argument): the fewest digits that parse back to v.
  const std::to_chars_result r = std::to_chars(out, out + kJsonNumberChars - 2, v);
  char* end = r.ptr;
  bool integral = true;
  for (const char* p = out; p != end; ++p)
    if (*p == '.' || *p == 'e') {
      integral = false;
      break;
    }
  if (integral) {
    end[0] = '.';
    end[1] = '0';
    end += 2;
  }
  return end;
}

void append_json_number(std::string& text, double v) {
  char buffer[kJsonNumberChars];
  text.append(buffer, write_json_number(buffer, v));
}

// ---------------------------------------------------------------------------------------------
// Values

namespace {

std::string dump_scalar(const ordered_json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

bool is_flat(const ordered_json& j) {
  return std::none_of(j.begin(), j.end(), [](const ordered_json& e) { return e.is_structured(); });
}

void write_compact(std::ostream& out, const ordered_json& j, int indent) {
  const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
  if (!j.is_structured()) {
    out << dump_scalar(j);
  } else if (j.empty()) {
    out << (j.is_array() ? "[]" : "{}");
  } else if (j.is_array() && is_flat(j)) {
    out << '[';
    for (std::size_t k = 0; k < j.size(); ++k) out << (k ? ", " : "") << dump_scalar(j[k]);
    out << ']';
  } else if (j.is_array()) {
    out << "[\n";
    for (std::size_t k = 0; k < j.size(); ++k) {
      out << (k ? ",\n" : "") << pad;
      write_compact(out, j[k], indent + 2);
    }
    out << '\n' << std::string(static_cast<std::size_t>(indent), ' ') << ']';
  } else {
    out << "{\n";
    bool first = true;
    for (const auto& [key, value] : j.items()) {
      out << (first ? "" : ",\n") << pad << dump_scalar(ordered_json(key)) << ": ";
      write_compact(out, value, indent + 2);
      first = false;
    }
    out << '\n' << std::string(static_cast<std::size_t>(indent), ' ') << '}';
  }
}

} // namespace

std::string json_text_at(const ordered_json& j, int indent) {
  std::ostringstream out;
  write_compact(out, j, indent);
  return out.str();
}

std::string json_text(const ordered_json& j) {
  std::ostringstream out;
  write_compact(out, j, 0);
  out << '\n';
  return out.str();
}

ordered_json positions_to_json(const Eigen::VectorXd& x) {
  ordered_json a = ordered_json::array();
  for (Eigen::Index i = 0; i + 1 < x.size(); i += 2) a.push_back(ordered_json::array({x[i], x[i + 1]}));
  return a;
}

ordered_json vector_to_json(const Eigen::VectorXd& v) {
  ordered_json a = ordered_json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

JsonObjectWriter::JsonObjectWriter(Sink& w, int indent) : w_(w), indent_(indent) { w_.write("{"); }

Sink& JsonObjectWriter::key(const std::string& key) {
  w_.write(first_ ? "\n" : ",\n");
  first_ = false;
  w_.write(std::string(static_cast<std::size_t>(indent_ + 2), ' '));
  w_.write(json_text_at(ordered_json(key), 0));
  w_.write(": ");
  return w_;
}

void JsonObjectWriter::member(const std::string& k, const ordered_json& value) {
  key(k).write(json_text_at(value, indent()));
}

void JsonObjectWriter::close() {
  if (first_) {
    w_.write("}");
    return;
  }
  w_.write("\n");
  w_.write(std::string(static_cast<std::size_t>(indent_), ' '));
  w_.write("}");
}

void write_positions_json(Sink& w, const Eigen::VectorXd& x, int indent) {
  if (x.size() < 2) {
    w.write("[]");
    return;
  }
  const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
  char line[2 * kJsonNumberChars + 64];
  w.write("[\n");
  for (Eigen::Index i = 0; i + 1 < x.size(); i += 2) {
    char* p = line;
    if (i > 0) {
      *p++ = ',';
      *p++ = '\n';
    }
    w.write(line, static_cast<std::size_t>(p - line));
    w.write(pad);
    p = line;
    *p++ = '[';
    p = write_json_number(p, x[i]);
    *p++ = ',';
    *p++ = ' ';
    p = write_json_number(p, x[i + 1]);
    *p++ = ']';
    w.write(line, static_cast<std::size_t>(p - line));
  }
  w.write("\n");
  w.write(std::string(static_cast<std::size_t>(indent), ' '));
  w.write("]");
}

void write_numbers_json(Sink& w, const double* v, std::size_t n) {
  char item[kJsonNumberChars + 2];
  w.write("[");
  for (std::size_t i = 0; i < n; ++i) {
    char* p = item;
    if (i > 0) {
      *p++ = ',';
      *p++ = ' ';
    }
    p = write_json_number(p, v[i]);
    w.write(item, static_cast<std::size_t>(p - item));
  }
  w.write("]");
}


std::vector<std::string> json_field_names() {
  std::vector<std::string> names = scalar_field_names();
  names.insert(names.begin() + 2, "cauchy_stress"); // energy_density, J, cauchy_stress, von_mises, sigma_…
  names.push_back("all");
  return names;
}

namespace {
ordered_json number_or_null(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }
} // namespace

ordered_json fields_to_json(const CellFields& fields, const std::vector<std::string>& names) {
  ordered_json j = ordered_json::object();
  for (const std::string& name : names) {
    ordered_json a = ordered_json::array();
    if (name == "cauchy_stress") {
      for (const Eigen::Matrix3d& s : fields.cauchy_stress) {
        ordered_json row = ordered_json::array();
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) row.push_back(number_or_null(s(i, k)));
        a.push_back(std::move(row));
      }
    } else {
      const Eigen::VectorXd v = scalar_field(fields, name);
      for (Eigen::Index t = 0; t < v.size(); ++t) a.push_back(number_or_null(v[t]));
    }
    j[name] = std::move(a);
  }
  return j;
}

void write_fields_json(Sink& w, const CellFields& fields, const std::vector<std::string>& names, int indent) {
  JsonObjectWriter o(w, indent);
  for (const std::string& name : names) {
    Sink& out = o.key(name);
    if (name != "cauchy_stress") {
      write_numbers_json(out, scalar_field(fields, name));
      continue;
    }
    // One row of 9 numbers (row-major) per triangle, one per line, as json_text lays it out.
    if (fields.cauchy_stress.empty()) {
      out.write("[]");
      continue;
    }
    const std::string pad(static_cast<std::size_t>(o.indent() + 2), ' ');
    out.write("[\n");
    double row[9];
    for (std::size_t t = 0; t < fields.cauchy_stress.size(); ++t) {
      if (t) out.write(",\n");
      out.write(pad);
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) row[3 * i + k] = fields.cauchy_stress[t](i, k);
      write_numbers_json(out, row, 9);
    }
    out.write("\n");
    out.write(std::string(static_cast<std::size_t>(o.indent()), ' '));
    out.write("]");
  }
  o.close();
}

} // namespace softmanip::io
