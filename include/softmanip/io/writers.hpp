#pragma once
/// @file io/writers.hpp
/// The output formats as one table. Each entry is a file extension, what it can write (a state, a
/// statics result, a time series, an IK result, a mesh) and a write function; the CLI, Python's
/// `result.write(path)` and the viewer's save all pick the format from this table by the path's
/// extension, so a new format is one new source file plus one line in output_formats()
/// (src/io/writers.cpp; see docs/extending.md, "Adding an output format").
///
/// Every write is atomic: the bytes go to a new hidden temporary file in the destination's folder
/// (created with O_EXCL | O_NOFOLLOW under a random name), which is flushed to disk and renamed
/// over the destination only when complete; a failure removes it, so a failed write leaves
/// nothing and an existing file stays as it was. A .pvd series is staged in one hidden folder and
/// its frames are renamed into place before the index.

#include "softmanip/ik/ik.hpp"
#include "softmanip/io/json_writer.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/render/render.hpp"
#include "softmanip/core/scene.hpp"

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace softmanip::io {

/// An output that could not be written: "cannot write \"path\": reason". `path` is the file the
/// caller asked for (never a temporary name).
struct WriteError : std::runtime_error {
  WriteError(std::string path, const std::string& reason)
      : std::runtime_error("cannot write \"" + path + "\": " + reason), path(std::move(path)) {}
  std::string path;
};

/// What an output holds (bits of OutputFormat::contents; OutputData::content is one of them).
enum Content : unsigned {
  state = 1u << 0,       ///< one configuration x of the body, with no record of a solve (render's conversion)
  equilibrium = 1u << 1, ///< a statics result: x*(u) and the solve's summary
  time_series = 1u << 2, ///< frames x(t_k) of a simulation
  ik_result = 1u << 3,   ///< an inverse-kinematics result (ik_result_json)
  mesh = 1u << 4,        ///< the scene's mesh and groups
};

/// The inputs of an IK result record, the one serialisation of an IK run (ik_result_json).
struct IkRecord {
  const Scene* scene = nullptr;   ///< the scene as solved: its features, targets and `ik` settings
  const Model* model = nullptr;
  const IkResult* result = nullptr;
  IkSettings settings;
  double time_ms = 0.0;           ///< wall time of the solve
  double max_stretch_threshold = 3.0; ///< the principal stretch above which the record flags "exceeded"
};

/// The IK result record: control, positions, [fields], objective, max_feature_error, iterations,
/// converged, reachable, outcome ("reached" | "stationary" | "iteration-limit"),
/// handle_angles_degrees (wrapped to (−180°, 180°]), max_stretch {value, triangle, threshold,
/// exceeded}, active_bounds [{control, name, bound, value}], message, [initial_statics], history
/// (O per iteration), history_detail, method, gradient, regularizer {kind, weight,
/// continuation}, features (their positions at x), targets, rigid_fit {angle, rms, translation},
/// time_ms and the scene. `fields` lists json_field_names() to include (empty: none).
nlohmann::ordered_json ik_result_json(const IkRecord& record, const std::vector<std::string>& fields = {});
/// Per actuator of the model (Model::actuator_specs, in order): {"kind", "index" (among its kind),
/// "controls": {name: value in u}, and each of its kind's measures (ActuatorKind::measures, e.g. a
/// cable's "length") at x}. The statics and IK JSON carry it as "actuators" when there are any.
nlohmann::ordered_json actuators_json(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u);
/// "reached", "stationary" or "iteration-limit": how an IK run ended.
const char* ik_outcome(const IkResult& result);
/// The movable handles' angles in degrees, as u holds them or wrapped to (−180°, 180°].
Eigen::VectorXd handle_angles_degrees(const Eigen::VectorXd& u, const Model& model, bool wrapped);

/// Frames of a simulation, for Content::time_series.
struct TimeSeries {
  double timestep = 0.0;
  std::vector<double> times;             ///< t_k, one per frame
  std::vector<Eigen::VectorXd> positions; ///< x(t_k), one per frame
  std::vector<Eigen::VectorXd> controls;  ///< u(t_k) per frame, or empty when u is constant
};

/// What a writer may draw on. Only what `content` needs must be set.
struct OutputData {
  /// The data of `content` at the state (x, u) of `scene` (its model built from it); the rest as default.
  static OutputData of(Content content, const Scene& scene, const Model& model, const Eigen::VectorXd& x,
                       const Eigen::VectorXd& u) {
    OutputData d;
    d.content = content;
    d.scene = &scene;
    d.model = &model;
    d.x = x;
    d.u = u;
    return d;
  }
  Content content = state;
  const Scene* scene = nullptr; ///< always
  const Model* model = nullptr; ///< always (built from scene)
  Eigen::VectorXd x;            ///< the state (a series: its last frame; an IK result: the solution's equilibrium)
  Eigen::VectorXd u;            ///< its controls
  /// equilibrium / time_series JSON: members written after positions, control and fields (a
  /// series: after the frames and "control").
  nlohmann::ordered_json summary = nlohmann::ordered_json::object();
  const TimeSeries* series = nullptr; ///< time_series
  const IkRecord* ik = nullptr;       ///< ik_result
  std::vector<std::string> json_fields; ///< cell fields in a JSON output (json_field_names())
  /// JSON: writes the scene's members last; empty: the scene embedded under "scene".
  std::function<void(JsonObjectWriter&)> scene_members;
  RenderOptions picture; ///< pictures: size, title, coloring
};

/// Where a write goes. With `staged` empty the writer writes `path` atomically itself; otherwise
/// it fills the existing file `staged` (created by the caller's own staging, which renames it
/// later) and names `path` in its messages.
struct OutputTarget {
  std::string path;
  std::string staged;
};

struct OutputFormat {
  std::string_view extension;   ///< lower case, with the dot: ".vtu"
  std::string_view description; ///< "VTK XML unstructured grid"
  unsigned contents = 0;        ///< the Content bits it can write
  bool picture = false;         ///< a drawing of the state (not its data)
  /// A self-describing result (JSON): OutputData::json_fields picks its cell fields and it
  /// carries its scene (the others carry every field, or none, and no scene).
  bool record = false;
  /// Writes one file per frame beside it (.pvd: "<stem>_0000.vtu", …), so a caller streaming a
  /// long run writes the frames as they come (the CLI's simulate).
  bool series_files = false;
  /// Writes `data` (data.content is one of `contents`). Throws WriteError on an I/O error,
  /// InputError for data it cannot hold.
  void (*write)(const OutputData& data, const OutputTarget& target) = nullptr;
  bool writes(Content c) const { return (contents & c) != 0; }
};

/// The table, in the order messages list it.
const std::vector<OutputFormat>& output_formats();
/// Lower-case extension of `path` including the dot ("" if none).
std::string extension_of(const std::string& path);
/// The table's entry for `path`'s extension (case-insensitive), or nullptr.
const OutputFormat* find_output_format(const std::string& path);
/// The entries writing any of the Content bits `contents`, pictures included or not.
std::vector<const OutputFormat*> output_formats_for(unsigned contents, bool pictures = true, bool data = true);
/// ".json, .vtu or .pvd"
std::string extensions_text(const std::vector<const OutputFormat*>& formats);
/// The entry for `path` if it writes `content`; else throws InputError(path, "unsupported
/// extension \".x\" (expected .a, .b or .c)") listing the entries that do.
const OutputFormat& output_format_for(const std::string& path, Content content);

/// Writes `data` to `path` with the table's entry for its extension, atomically. Throws
/// InputError (unsupported extension, missing data) or WriteError (I/O; a destination that is a
/// directory, a device, a FIFO or a socket: only regular files are ever replaced).
void write_output(const std::string& path, const OutputData& data);

/// A new random name ".<file name>.<8 random characters>.tmp" in `path`'s folder, for a temporary
/// (file or folder) that is renamed over `path` when complete; the caller creates it exclusively
/// and tries another name if it exists.
std::string hidden_sibling(const std::filesystem::path& path);
/// Throws WriteError(path, …) when `path` exists and is not a regular file (also through a symlink).
void require_replaceable(const std::string& path);

/// A file written atomically (see the file comment), or, with a non-empty `staged`, into a file
/// the caller staged. Buffered; commit() flushes, fsyncs, closes and renames; the destructor
/// removes an uncommitted temporary of its own.
class AtomicFile : public Sink {
public:
  explicit AtomicFile(const OutputTarget& target);
  explicit AtomicFile(const std::string& path) : AtomicFile(OutputTarget{path, {}}) {}
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile() override;
  using Sink::write;
  void write(const char* data, std::size_t size) override;
  void commit();

private:
  void flush();
  std::string path_, temporary_;
  bool own_ = false;
  int fd_ = -1;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
};

/// Writes a VTK XML UnstructuredGrid of the state x: points (z = 0), point data displacement and
/// rest_position, cell data energy_density, J, cauchy_stress (9 components), von_mises; raw
/// binary appended data with UInt64 headers; with `has_time`, a TimeValue field.
void write_vtu(Sink& w, const Model& model, const Eigen::VectorXd& x, const CellFields& fields, double time = 0.0,
               bool has_time = false);
/// The pieces of a .pvd collection: header, one DataSet line per frame (file relative to the .pvd), footer.
std::string pvd_header();
std::string pvd_dataset(double time, const std::string& file);
std::string pvd_footer();
/// The scene embedded as the member "scene" of `o` (scene_to_json's text indented to its depth).
void write_embedded_scene(JsonObjectWriter& o, const Scene& scene);

} // namespace softmanip::io
