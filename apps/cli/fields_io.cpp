// Cell fields in the result JSON (--fields) and the VTK outputs: one state as a VTK XML
// UnstructuredGrid (.vtu, raw binary appended data) and a time series as a .pvd collection of
// .vtu files. Both go through the OutputTransaction like every other output.

#include "cli.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

namespace softmanip::cli {

using nlohmann::ordered_json;

std::vector<std::string> json_field_names() {
  std::vector<std::string> names = scalar_field_names();
  names.insert(names.begin() + 2, "cauchy_stress"); // energy_density, J, cauchy_stress, von_mises, sigma_…
  names.push_back("all");
  return names;
}

namespace {
std::string unknown_field(const std::string& name, const std::vector<std::string>& known) {
  std::string list;
  for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
  const std::string best = closest_name(name, known);
  return "unknown field \"" + name + "\"" + (best.empty() ? "" : "; did you mean '" + best + "'?") +
         " (expected one of: " + list + ")";
}
} // namespace

void check_scalar_field_name(const std::string& option, const std::string& name) {
  const std::vector<std::string>& known = scalar_field_names();
  if (std::find(known.begin(), known.end(), name) == known.end()) throw InputError(option, unknown_field(name, known));
}

std::vector<std::string> parse_field_list(const std::string& option, const std::string& text) {
  const std::vector<std::string> known = json_field_names();
  std::vector<std::string> names;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty())
      throw InputError(option, "item " + std::to_string(names.size() + 1) + " is empty in \"" + text +
                                   "\" (expected a comma list such as energy_density,J,von_mises)");
    if (std::find(known.begin(), known.end(), item) == known.end()) throw InputError(option, unknown_field(item, known));
    if (std::find(names.begin(), names.end(), item) != names.end())
      throw InputError(option, "field \"" + item + "\" is listed twice");
    names.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (std::find(names.begin(), names.end(), "all") != names.end()) {
    if (names.size() > 1) throw InputError(option, "\"all\" already lists every field; give it alone");
    names = json_field_names();
    names.pop_back(); // "all"
  }
  return names;
}

std::vector<std::string> json_fields_for(const std::string& option, const std::string& output,
                                         const std::string& fields) {
  if (fields.empty()) return {};
  if (output.empty()) throw InputError("--fields", "needs a JSON " + option + " to write the fields into");
  const std::string ext = extension_of(output);
  if (ext != ".json")
    throw InputError("--fields", "applies to JSON output; a " + ext + " " + option +
                                     " always carries every field (energy_density, J, cauchy_stress, von_mises)");
  return parse_field_list("--fields", fields);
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

void write_fields_json(Writer& w, const CellFields& fields, const std::vector<std::string>& names, int indent) {
  JsonObjectWriter o(w, indent);
  for (const std::string& name : names) {
    Writer& out = o.key(name);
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

// ---------------------------------------------------------------------------------------------
// VTU

namespace {

bool little_endian() {
  const std::uint16_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

/// One array of the appended block: its XML attributes and its raw bytes.
struct AppendedArray {
  std::string attributes; ///< type="…" Name="…" NumberOfComponents="…"
  std::vector<char> bytes;
};

template <class T>
AppendedArray make_array(std::string attributes, const std::vector<T>& values) {
  AppendedArray a{std::move(attributes), std::vector<char>(values.size() * sizeof(T))};
  if (!values.empty()) std::memcpy(a.bytes.data(), values.data(), a.bytes.size());
  return a;
}

std::vector<double> points3(const Eigen::VectorXd& x) {
  const std::size_t n = static_cast<std::size_t>(x.size() / 2);
  std::vector<double> p(3 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    p[3 * i] = x[static_cast<Eigen::Index>(2 * i)];
    p[3 * i + 1] = x[static_cast<Eigen::Index>(2 * i + 1)];
  }
  return p;
}

std::vector<double> values_of(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
    case '&': out += "&amp;"; break;
    case '<': out += "&lt;"; break;
    case '>': out += "&gt;"; break;
    case '"': out += "&quot;"; break;
    case '\'': out += "&apos;"; break;
    default: out += c;
    }
  }
  return out;
}

/// The shortest decimal text that reads back as v.
std::string exact(double v) {
  std::string text;
  for (int precision = 15; precision <= 17; ++precision) {
    std::ostringstream s;
    s.precision(precision);
    s << v;
    text = s.str();
    if (std::strtod(text.c_str(), nullptr) == v) break;
  }
  return text;
}

} // namespace

void write_vtu(Writer& w, const Model& model, const Eigen::VectorXd& x, const CellFields& fields, double time,
               bool has_time) {
  const std::size_t N = static_cast<std::size_t>(model.num_nodes);
  const std::size_t T = model.triangles.size();
  std::vector<AppendedArray> point_data, cell_data, points, cells;
  point_data.push_back(
      make_array("type=\"Float64\" Name=\"displacement\" NumberOfComponents=\"3\"", points3(x - model.rest)));
  point_data.push_back(
      make_array("type=\"Float64\" Name=\"rest_position\" NumberOfComponents=\"3\"", points3(model.rest)));
  cell_data.push_back(make_array("type=\"Float64\" Name=\"energy_density\"", values_of(fields.energy_density)));
  cell_data.push_back(make_array("type=\"Float64\" Name=\"J\"", values_of(fields.J)));
  {
    std::vector<double> s(9 * T);
    for (std::size_t t = 0; t < T; ++t)
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) s[9 * t + static_cast<std::size_t>(3 * i + k)] = fields.cauchy_stress[t](i, k);
    cell_data.push_back(make_array("type=\"Float64\" Name=\"cauchy_stress\" NumberOfComponents=\"9\"", s));
  }
  cell_data.push_back(make_array("type=\"Float64\" Name=\"von_mises\"", values_of(fields.von_mises)));
  { // the material region of each triangle (0: the scene's "material"; r: "materials"[r − 1])
    std::vector<std::int64_t> region(T);
    for (std::size_t t = 0; t < T; ++t) region[t] = model.region(t);
    cell_data.push_back(make_array("type=\"Int64\" Name=\"region\"", region));
  }
  points.push_back(make_array("type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"", points3(x)));
  {
    std::vector<std::int64_t> connectivity(3 * T), offsets(T);
    std::vector<std::uint8_t> types(T, 5); // VTK_TRIANGLE
    for (std::size_t t = 0; t < T; ++t) {
      for (std::size_t a = 0; a < 3; ++a) connectivity[3 * t + a] = model.triangles[t][a];
      offsets[t] = static_cast<std::int64_t>(3 * (t + 1));
    }
    cells.push_back(make_array("type=\"Int64\" Name=\"connectivity\"", connectivity));
    cells.push_back(make_array("type=\"Int64\" Name=\"offsets\"", offsets));
    cells.push_back(make_array("type=\"UInt8\" Name=\"types\"", types));
  }

  std::uint64_t offset = 0;
  std::ostringstream head;
  const auto section = [&](const std::string& indent, std::vector<AppendedArray>& arrays) {
    for (const AppendedArray& a : arrays) {
      head << indent << "<DataArray " << a.attributes << " format=\"appended\" offset=\"" << offset << "\"/>\n";
      offset += sizeof(std::uint64_t) + a.bytes.size();
    }
  };
  head << "<?xml version=\"1.0\"?>\n"
       << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\""
       << (little_endian() ? "LittleEndian" : "BigEndian") << "\" header_type=\"UInt64\">\n"
       << "  <UnstructuredGrid>\n";
  if (has_time)
    head << "    <FieldData>\n"
         << "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">"
         << exact(time) << "</DataArray>\n"
         << "    </FieldData>\n";
  head << "    <Piece NumberOfPoints=\"" << N << "\" NumberOfCells=\"" << T << "\">\n"
       << "      <PointData Vectors=\"displacement\">\n";
  section("        ", point_data);
  head << "      </PointData>\n"
       << "      <CellData Scalars=\"energy_density\" Tensors=\"cauchy_stress\">\n";
  section("        ", cell_data);
  head << "      </CellData>\n"
       << "      <Points>\n";
  section("        ", points);
  head << "      </Points>\n"
       << "      <Cells>\n";
  section("        ", cells);
  head << "      </Cells>\n"
       << "    </Piece>\n"
       << "  </UnstructuredGrid>\n"
       << "  <AppendedData encoding=\"raw\">\n   _";
  w.write(head.str());
  for (auto* group : {&point_data, &cell_data, &points, &cells})
    for (const AppendedArray& a : *group) {
      const std::uint64_t size = a.bytes.size();
      w.write(reinterpret_cast<const char*>(&size), sizeof size);
      w.write(a.bytes.data(), a.bytes.size());
    }
  w.write("\n  </AppendedData>\n</VTKFile>\n");
}

void stage_vtu(OutputTransaction& out, const std::string& option, const std::string& path, const Model& model,
               const Eigen::VectorXd& x) {
  Writer w = out.open(option, path);
  write_vtu(w, model, x, cell_fields(model, x));
  w.close();
}

FrameNames pvd_frame_names(const std::string& pvd_path, std::size_t count) {
  const std::filesystem::path p(pvd_path);
  FrameNames f;
  f.folder = p.parent_path().string();
  f.prefix = p.stem().string() + "_";
  f.suffix = ".vtu";
  f.count = count;
  for (std::size_t c = count > 0 ? count - 1 : 0; c >= 10000; c /= 10) ++f.digits;
  return f;
}

namespace {
std::string pvd_header() {
  return std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"") +
         (little_endian() ? "LittleEndian" : "BigEndian") + "\">\n  <Collection>\n";
}
std::string pvd_dataset(double time, const std::string& file) {
  return "    <DataSet timestep=\"" + exact(time) + "\" group=\"\" part=\"0\" file=\"" + xml_escape(file) + "\"/>\n";
}
constexpr const char* pvd_footer = "  </Collection>\n</VTKFile>\n";
} // namespace

PvdSeries::PvdSeries(OutputTransaction& out, const std::string& option, const std::string& pvd_path,
                     const FrameNames& frames)
    : out_(out), frames_(frames) {
  out_.stage_series(option, pvd_path, frames_);
  index_.emplace(out_.open_series_index());
  index_->write(pvd_header());
}

void PvdSeries::add(const Model& model, const Eigen::VectorXd& x, double time) {
  Writer w = out_.open_series_member(written_);
  write_vtu(w, model, x, cell_fields(model, x), time, true);
  w.close();
  index_->write(pvd_dataset(time, frames_.name(written_)));
  ++written_;
}

void PvdSeries::finish() {
  index_->write(pvd_footer);
  index_->close();
}

} // namespace softmanip::cli
