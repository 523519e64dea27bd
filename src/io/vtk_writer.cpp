// The VTK outputs: one state as a VTK XML UnstructuredGrid (.vtu, raw binary appended data) and a
// time series as a .pvd collection of .vtu files (softmanip/io/writers.hpp).

#include "softmanip/io/writers.hpp"

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <cerrno>
#include <fcntl.h>
#include <filesystem>
#include <random>
#include <sys/stat.h>
#include <unistd.h>

namespace softmanip::io {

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

void write_vtu(Sink& w, const Model& model, const Eigen::VectorXd& x, const CellFields& fields, double time,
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
  // Field data: the time of a series frame, and each actuator kind's measures at x
  // ("cable_0_length", "cavity_1_area", …), one value each.
  std::vector<std::pair<std::string, double>> field_data;
  if (has_time) field_data.emplace_back("TimeValue", time);
  {
    std::vector<int> per_kind(actuator_kinds().size(), 0);
    for (const ActuatorSpec& spec : model.actuator_specs) {
      const ActuatorKind& kind = *spec.kind();
      const int index = per_kind[static_cast<std::size_t>(actuator_kind_index(kind))]++;
      for (const ActuatorMeasure& m : kind.measures)
        field_data.emplace_back(std::string(kind.name) + "_" + std::to_string(index) + "_" + m.name, m.value(spec, x));
    }
  }
  if (!field_data.empty()) {
    head << "    <FieldData>\n";
    for (const auto& [name, value] : field_data)
      head << "      <DataArray type=\"Float64\" Name=\"" << xml_escape(name)
           << "\" NumberOfTuples=\"1\" format=\"ascii\">" << exact(value) << "</DataArray>\n";
    head << "    </FieldData>\n";
  }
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

std::string pvd_header() {
  return std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"") +
         (little_endian() ? "LittleEndian" : "BigEndian") + "\">\n  <Collection>\n";
}
std::string pvd_dataset(double time, const std::string& file) {
  return "    <DataSet timestep=\"" + exact(time) + "\" group=\"\" part=\"0\" file=\"" + xml_escape(file) + "\"/>\n";
}
std::string pvd_footer() { return "  </Collection>\n</VTKFile>\n"; }


} // namespace softmanip::io

namespace softmanip::io {

void write_vtu_output(const OutputData& d, const OutputTarget& target) {
  AtomicFile f(target);
  const bool timed = d.content == time_series && d.series != nullptr && !d.series->times.empty();
  write_vtu(f, *d.model, d.x, cell_fields(*d.model, d.x), timed ? d.series->times.back() : 0.0, timed);
  f.commit();
}

namespace {
/// A series' staging folder "<dir>/.<name>.XXXXXXXX.tmp/": removed with what it still holds
/// unless every file was renamed out of it.
struct StagingFolder {
  std::string folder;
  std::vector<std::string> files;
  ~StagingFolder() {
    for (const std::string& f : files) ::unlink((folder + "/" + f).c_str());
    if (!folder.empty()) ::rmdir(folder.c_str());
  }
};
} // namespace

void write_pvd_output(const OutputData& d, const OutputTarget& target) {
  if (d.series == nullptr || d.series->positions.empty()) throw InputError(target.path, "no frames to write");
  const TimeSeries& s = *d.series;
  namespace fs = std::filesystem;
  const fs::path p(target.path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  StagingFolder staging;
  for (int attempt = 0; attempt < 100 && staging.folder.empty(); ++attempt) {
    const std::string name = hidden_sibling(p);
    if (::mkdir(name.c_str(), 0700) == 0) staging.folder = name;
    else if (errno != EEXIST) throw WriteError(target.path, std::strerror(errno));
  }
  if (staging.folder.empty()) throw WriteError(target.path, "no free temporary name");
  // Frames "<stem>_0000.vtu", … beside the .pvd (at least 4 digits, as the CLI names them).
  std::size_t width = 4;
  for (std::size_t c = s.positions.size() - 1; c >= 10000; c /= 10) ++width;
  const auto create = [&](const std::string& shown, const std::string& file) {
    const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd < 0) throw WriteError(shown, std::strerror(errno));
    ::close(fd);
  };
  std::string index = pvd_header();
  for (std::size_t k = 0; k < s.positions.size(); ++k) {
    std::string number = std::to_string(k);
    number.insert(0, width > number.size() ? width - number.size() : 0, '0');
    const std::string name = p.stem().string() + "_" + number + ".vtu";
    const std::string shown = (dir / name).string(), staged = staging.folder + "/" + name;
    const double time = k < s.times.size() ? s.times[k] : static_cast<double>(k) * s.timestep;
    staging.files.push_back(name);
    create(shown, staged);
    AtomicFile frame(OutputTarget{shown, staged});
    write_vtu(frame, *d.model, s.positions[k], cell_fields(*d.model, s.positions[k]), time, true);
    frame.commit();
    index += pvd_dataset(time, name);
  }
  index += pvd_footer();
  for (std::size_t k = 0; k < s.positions.size(); ++k) require_replaceable((dir / staging.files[k]).string());
  const std::string index_name = p.filename().string();
  std::string index_file = target.staged;
  if (index_file.empty()) {
    index_file = staging.folder + "/" + index_name;
    staging.files.push_back(index_name);
    create(target.path, index_file);
  }
  {
    AtomicFile f(OutputTarget{target.path, index_file});
    f.write(index);
    f.commit();
  }
  // The frames first, the index last: a reader that finds the .pvd finds every file it names.
  std::size_t renamed = 0;
  const std::size_t frames = s.positions.size();
  for (; renamed < frames; ++renamed) {
    const std::string& name = staging.files[renamed];
    if (std::rename((staging.folder + "/" + name).c_str(), (dir / name).string().c_str()) != 0) {
      const std::string reason = std::strerror(errno);
      for (std::size_t k = 0; k < renamed; ++k) ::unlink((dir / staging.files[k]).string().c_str());
      throw WriteError((dir / name).string(), reason);
    }
  }
  if (target.staged.empty() && std::rename(index_file.c_str(), target.path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    for (std::size_t k = 0; k < frames; ++k) ::unlink((dir / staging.files[k]).string().c_str());
    throw WriteError(target.path, reason);
  }
  staging.files.clear(); // all renamed: the destructor removes the empty folder
}

} // namespace softmanip::io
