#pragma once
/// @file cli.hpp
/// Internals of the `softmanip` command-line tool: exit statuses, option parsing helpers, JSON
/// input/output and the subcommands. Nothing here is part of the library's public API.
///
/// Exit statuses (also printed in the --help footer):
///   0  success
///   1  a check failed (check-derivatives, check-gradient)
///   2  bad input: scene errors (InputError), bad options, command-line parse errors,
///      unsupported output extensions, unwritable output paths
///   3  a solve failed (statics not converged, a dynamics step failed, a non-finite result)
///   4  out of memory: the run would not fit (memory_check, before allocating) or an allocation
///      failed (std::bad_alloc, softmanip::OutOfMemoryError from the factorization); or an
///      internal error (an unexpected exception: a bug in softmanip)
/// On status 2, 3 or 4 no output file is written: inputs and output paths are validated before
/// solving, and every output is staged in a temporary file and renamed into place only at the end.

#include "softmanip/energy/fields.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/render/render.hpp"
#include "softmanip/actuators/controls.hpp"
#include "softmanip/core/scene.hpp"
#include "softmanip/core/validate.hpp" // the argument checks the CLI shares with Python
#include "softmanip/io/json_writer.hpp"
#include "softmanip/io/writers.hpp" // the output formats' table

#include <Eigen/Core>
#include <chrono>
#include <functional>
#include <optional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace softmanip::cli {

enum ExitStatus : int {
  exit_success = 0,
  exit_check_failed = 1,
  exit_bad_input = 2,
  exit_solve_failed = 3,
  exit_internal_error = 4,
  exit_out_of_memory = 4, ///< shares 4 with internal errors: neither is the input's fault
};

/// "out of memory: …" for an allocation failure: OutOfMemoryError's own text (with the memory the
/// factorization needs), or a generic one for any other std::bad_alloc.
std::string out_of_memory_text(const std::exception& e);

/// The --help footer describing the exit statuses.
extern const char* const exit_status_help;

/// A solve that did not succeed (exit status 3). `where` names the solve ("statics", "step 12").
struct SolveError : std::runtime_error {
  SolveError(std::string where, const std::string& problem)
      : std::runtime_error(where + ": " + problem), where(std::move(where)) {}
  std::string where;
};

// ---------------------------------------------------------------------------------------------
// options.cpp

/// Long options whose values are numbers or number lists; see normalize_arguments.
extern const std::vector<std::string_view> numeric_options;

/// The option with an optional numeric value, "--regularize [W]"; see normalize_arguments.
extern const char* const regularize_option;
/// The value a bare "--regularize" stands for: kDefaultRegularizerWeight, written exactly.
std::string default_regularize_text();

/// Copies argv, joining "--opt VALUE" into "--opt=VALUE" for the options in `numeric_options` when
/// VALUE starts like a negative number ("-0.1,…", "-.5"). CLI11 2.1 takes "-0.1" for a value (a
/// dash followed by a digit is not a known short flag) but "-.5" for an unknown flag; joining makes
/// both spellings of every negative list work the same way.
///
/// "--regularize" is joined with the next argument when that argument reads as one number
/// ("0.3", "-1", "inf"), and becomes "--regularize=<default weight>" otherwise. CLI11 cannot tell
/// an optional value from a positional: "ik --regularize default --method lbfgs" would take the
/// scene "default" for the weight. So a scene file whose name is a number needs "--regularize=W"
/// or the scene before the option.
std::vector<std::string> normalize_arguments(int argc, const char* const* argv);

/// Parses a comma-separated list of finite numbers ("-0.1, 0,2e-3"); an empty string is an empty
/// list. Throws InputError(option, …) on an empty item, a non-number or a non-finite value.
Eigen::VectorXd parse_number_list(const std::string& option, const std::string& text);

/// The controls u: `text` parsed as a list of numbers and checked by check_control
/// (validate.hpp), or the scene's control when the option was not given. Throws
/// InputError("--control", …).
Eigen::VectorXd parse_control(const std::string& text, bool given, const Scene& scene);

/// Kinds of output of the CLI's options. The extensions each accepts come from the library's
/// output table (softmanip/io/writers.hpp) by what the format writes; with today's table:
enum class OutputKind {
  json,    ///< a record (JSON): .json
  picture, ///< a picture of a state: .png, .svg or .pdf (--png, --plot)
  state,   ///< data of a statics or IK result: .json or .vtu (statics, ik --output)
  frames,  ///< data of a time series: .json, .vtu (last frame) or .pvd (simulate --output)
  picture_or_vtu, ///< a state without a solve record, drawn or as data: .png, .svg, .pdf or .vtu (render)
  mesh,    ///< a mesh: .msh (mesh --output)
};

using io::extension_of; ///< lower-case extension with the dot (the output table's)

/// A value of the user's (a path, an option's value, a JSON token) cut for a message to at most
/// about 80 bytes: its start, "…" and its length ("aaaa… (10485760 bytes)"); unchanged when short.
std::string excerpt(std::string_view text);

// ---------------------------------------------------------------------------------------------
// json_io.cpp: the run's inputs and outputs, and staged output files

// Two paths name the same file when they have the same identity: an existing file's device and
// inode (so another spelling, a symlink or a hard link to it is the same file), or, for a name
// that does not exist yet, its folder's device and inode and the name (a dangling symlink
// followed to the name it would create).

/// Checks an output path before any work is done: supported extension (case-insensitive), not an
/// input (require_not_an_input), an existing writable parent directory, nothing there but a
/// replaceable regular file (require_replaceable_file), and no other output of this run naming the
/// same file (note_output). Throws InputError(option, …).
void validate_output_path(const std::string& option, const std::string& path, OutputKind kind);
/// Remembers an input file of this run (scene, result, keyframes, a mesh file): validate_output_path
/// and OutputTransaction::stage refuse to write over it (exit 2), so a result never replaces its input.
void note_input(const std::string& path);
/// Throws InputError(option, …) when `path` is the same file as an input noted by note_input.
void require_not_an_input(const std::string& option, const std::string& path);
/// Throws InputError(option, …) unless `path` is new or an existing regular file that may be
/// replaced: a directory, a device, a FIFO or a socket (also through a symlink) is refused, since an
/// output renamed into place would replace it with a regular file; so is a file that is not
/// writable or has no write permission bits (also for root).
void require_replaceable_file(const std::string& option, const std::string& path);
/// Remembers output `path` of `option`; throws InputError(option, …) naming both options when an
/// output noted before is the same file.
void note_output(const std::string& option, const std::string& path);
/// Throws InputError(option_b, …) when two outputs are the same file.
void require_distinct_outputs(const std::string& option_a, const std::string& a, const std::string& option_b,
                              const std::string& b);

/// Numbered files of a series: "<folder>/<prefix><k><suffix>" for k = 0 … count−1, k written with
/// at least `digits` digits (a .pvd's frames: "dir/run_0000.vtu", …; pvd_frame_names).
struct FrameNames {
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::string folder; ///< "" for the working directory
  std::string prefix, suffix;
  std::size_t digits = 4;
  std::size_t count = 0;
  std::string name(std::size_t k) const; ///< "run_0003.vtu"
  std::string path(std::size_t k) const; ///< "dir/run_0003.vtu"
  /// k when `name` (a file name, no folder) is member k < count; npos otherwise.
  std::size_t index_of(const std::string& name) const;
};
/// Checks the members of a series written for `option` beside `collection` before any work is
/// done, in one pass over their folder (not one look-up per member: a 2M-step run has 2M names):
/// each that exists must be replaceable (require_replaceable_file), and none may be the same file
/// as an input or another output of this run. Throws InputError(option, …).
void check_frame_files(const std::string& option, const std::string& collection, const FrameNames& frames);

class Writer;
struct TrackedTemporary; // json_io.cpp
struct TrackedSeries;    // json_io.cpp

/// Output files staged under temporary names and renamed into place together by commit(); the
/// destructor removes whatever was staged but not committed, so a failure leaves nothing behind.
class OutputTransaction {
public:
  OutputTransaction() = default;
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;
  ~OutputTransaction();

  /// Registers `path` (written for `option`) and returns the temporary name to write instead: a new
  /// file "<dir>/.<name>.XXXXXX.tmp[.png|.svg|.pdf]" in the same folder, created with O_EXCL and
  /// O_NOFOLLOW under a random name (so a planted file or symlink is never followed or reused);
  /// the picture extension lets the renderer pick the format. Removed again unless committed.
  std::string stage(const std::string& option, const std::string& path);
  /// Stages `path` and opens its temporary file for writing in pieces (streamed outputs).
  Writer open(const std::string& option, const std::string& path);
  /// Writes JSON text (write_json_text) to the staged temporary file for `path`. Throws
  /// InputError(option, …).
  void write_json(const std::string& option, const std::string& path, const nlohmann::ordered_json& j);
  /// Writes `text` as it is to the staged temporary file for `path`. Throws InputError(option, …).
  void write_text(const std::string& option, const std::string& path, const std::string& text);
  /// Stages a series (at most one per transaction): the numbered files `members` (written in
  /// order k = 0, 1, …) and the index file `index_path` beside them, all in one new hidden folder
  /// "<dir>/.<index name>.XXXXXXXX.tmp/" (mkdir under a random name), so that a run writing
  /// thousands of files has one temporary in the output folder at any moment, and nothing visible
  /// until commit().
  void stage_series(const std::string& option, const std::string& index_path, const FrameNames& members);
  /// Creates member k (the next one) of the series and opens it for writing; its close() fsyncs it.
  Writer open_series_member(std::size_t k);
  /// Creates the series' index file and opens it for writing; its close() fsyncs it.
  Writer open_series_index();
  /// Flushes every staged file to disk (fsync) and renames it into place: a series' members
  /// first, then the staged files in order, the series' index last. Throws InputError(option, …)
  /// if that fails, after undoing the renames already done.
  void commit();

private:
  struct Staged {
    std::string option, path, temporary;
    TrackedTemporary* tracked = nullptr; ///< its entry for remove_temporaries_on_interrupt
  };
  struct Series {
    std::string option, index_path;
    FrameNames members;
    std::string folder;                ///< the staging folder
    TrackedSeries* tracked = nullptr;  ///< its entry for remove_temporaries_on_interrupt
  };
  std::vector<Staged> staged_;
  std::optional<Series> series_;
};

/// Installs SIGINT, SIGTERM and SIGHUP handlers that remove every staged, uncommitted temporary
/// file and then end the process by the same signal (a long simulate streams its frames into
/// temporaries; Ctrl-C must not leave them behind). Called once by main; the CLI's only handlers.
void remove_temporaries_on_interrupt();

/// A file being written in pieces through a buffer (a streamed output: simulate's frames, a VTU).
/// Write errors throw InputError(option, "cannot write \"path\": reason"). close() flushes and
/// closes; the destructor closes without throwing (the OutputTransaction removes the file).
class Writer : public io::Sink {
public:
  Writer(std::string option, std::string path, const std::string& temporary);
  Writer(Writer&& other) noexcept;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  ~Writer() override;
  using io::Sink::write;
  void write(const char* data, std::size_t size) override;
  /// Flushes the buffer and closes the file (throws on a write or close error).
  void close();
  /// close() also flushes the file to disk (fsync).
  void sync_on_close() { sync_ = true; }

private:
  void flush();
  std::string option_, path_;
  int fd_ = -1;
  bool sync_ = false;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
};

// The library's JSON writing (softmanip/io/json_writer.hpp), used by the streamed outputs.
using io::json_text;
using io::json_text_at;
using io::positions_to_json;
using io::vector_to_json;
using io::JsonObjectWriter;
using io::write_positions_json;
using io::write_numbers_json;

/// Where a result's scene comes from. A scene file is referred to ("scene_file": its path
/// relative to the result's folder, with "scene_file_size" and "scene_file_hash", and the same
/// two of the mesh file it reads), so a 200k-triangle result does not carry its mesh again; with
/// --embed-scene, and always for the built-in "default" scene (no file), the scene is embedded
/// under "scene" (scene_value).
struct SceneSource {
  std::string path;   ///< the scene argument as given ("default" or a file)
  bool embed = false; ///< --embed-scene
  /// Size and content_hash of the scene file and of its mesh file (0 and "" without one), taken by
  /// stamp_scene_files right after the scene was read, so the result records the files it was
  /// computed from even if they change while it solves.
  std::size_t scene_size = 0, mesh_size = 0;
  std::string scene_hash, mesh_hash;
};
/// A SceneSource for the scene file `path` (or "default") loaded as `scene`, stamped now (unless
/// embedding, which needs no stamp).
SceneSource stamp_scene_files(const Scene& scene, const std::string& path, bool embed);
/// Writes the scene members (see SceneSource) of a result written to `output`.
void write_scene_members(JsonObjectWriter& o, const Scene& scene, const SceneSource& source,
                         const std::string& output);
/// "fnv1a64:<16 hex digits>" of the bytes of `text` (FNV-1a, 64 bits): detects a changed file.
std::string content_hash(std::string_view text);

/// True when every entry is finite.
bool all_finite(const Eigen::VectorXd& v);

/// load_scene, with errors about the whole document (empty JSON path) reported at the file name.
/// Notes the scene and its mesh file as inputs (note_input) and prints the scene's warnings on
/// stderr ("softmanip: warning: …").
Scene load_scene_file(const std::string& path_or_default);
/// load_scene_file, with the time of its phases.
Scene load_scene_file(const std::string& path_or_default, SceneLoadTimings& timings);

/// What `render` draws: a scene with a configuration and controls.
struct LoadedState {
  Scene scene;
  Eigen::VectorXd x; ///< positions; empty means rest positions
  Eigen::VectorXd u; ///< controls
  std::string kind;  ///< "scene", "result" or "frames"
};

/// Reads a scene file (or "default"), a statics result JSON (detected by a "positions" key) or a
/// simulate frames JSON (a "frames" key; the last frame is used). A result's scene is the one
/// embedded under "scene", or else the file named by "scene_file" (relative to the result's
/// folder), which must still have the recorded "scene_file_size" and "scene_file_hash" (and its
/// mesh file the recorded "mesh_file_size" and "mesh_file_hash"). Throws InputError with the
/// JSON path ("/positions/3", "/scene/material/mu", "/scene_file_hash: the scene file … has
/// changed …", …).
LoadedState load_scene_or_result(const std::string& path);

// ---------------------------------------------------------------------------------------------
// resources.cpp: progress, --quiet, notes, the memory check

/// --quiet: no notes and no progress lines (warnings and errors still print).
void set_quiet(bool quiet);
bool quiet();
/// "softmanip: note: <text>" on stderr, unless --quiet.
void print_note(const std::string& text);
/// Names the phase now running ("building the model: 4e+06 triangles") on a progress line on
/// stderr: only when stderr is a terminal and without --quiet, and only once the run has lasted
/// about a second (a fast run prints nothing); redrawn every second with the phase's elapsed time.
void progress(const std::string& text);
/// Clears the progress line (before a result, an error or another kind of progress output).
void progress_done();
/// A NewtonSettings::progress that shows "<what>: Newton iteration k of at most N, |grad E| = …"
/// through progress(); empty (no callback) when progress lines are off.
std::function<void(const NewtonProgress&)> newton_progress(const std::string& what);
/// Refuses a scene whose estimated memory (estimate_memory, softmanip/core/memory_estimate.hpp) exceeds
/// what this process may still use: the smaller of /proc/meminfo's MemAvailable and what RLIMIT_AS
/// (ulimit -v) leaves. Throws OutOfMemoryError (exit 4) naming the bar's columns or rows
/// ("/mesh/bar/columns: a 1000000 × 3 bar has 4e+06 triangles and needs about 1.6 GB …").
void check_memory(const Scene& scene);
/// --no-memory-check turns check_memory off.
void set_memory_check(bool on);
/// True when this process runs under an address-space limit (RLIMIT_AS, ulimit -v).
bool address_space_limited();

// ---------------------------------------------------------------------------------------------
// commands.cpp: helpers shared by the subcommands

using Clock = std::chrono::steady_clock;
double milliseconds_since(Clock::time_point start);
/// Called first thing in main: the start of the run for --timings.
void note_main_start();
Clock::time_point main_start();
/// Milliseconds from the process's exec to main_start (dynamic loading, the libraries' own
/// initialization such as OpenBLAS's threads), from /proc/self/stat at clock-tick resolution
/// (10 ms); negative when unknown.
double exec_to_main_ms();

/// The --timings report: one line per phase on stderr, "softmanip: timing: <phase> <ms> ms".
class PhaseTimer {
public:
  explicit PhaseTimer(bool on) : on_(on), last_(main_start()) {} // the first phase starts at main
  /// Ends the phase running since the last call (or construction) under `name`.
  void phase(const std::string& name);
  /// A phase measured elsewhere; the next phase starts now.
  void add(const std::string& name, double ms);
  /// Prints every phase and the total (exec to now when known, else main to now).
  void print() const;
  bool on() const { return on_; }

private:
  bool on_;
  Clock::time_point last_;
  std::vector<std::pair<std::string, double>> phases_;
};
std::string format_number(double v, int precision = 6);
/// "1.23e-04"
std::string format_sci(double v);
/// "[0.1, -0.2, 0]"
std::string format_vector(const Eigen::VectorXd& v);
/// "default scene" for "default", else the path.
std::string scene_label(const std::string& path);
/// The picture options of `render` and of every --png: --range, --log, --rest, --axes, --scale-bar.
struct PictureOptions {
  std::string range; ///< "LO,HI" or "pLO,pHI"; empty: automatic
  std::string field; ///< --field NAME: the per-triangle field that colors the body; empty: energy_density
  bool log = false, rest = false, axes = false, scale_bar = false;
};
/// Parses them (InputError("--range", …)) into the render options every picture of this run uses.
void set_picture_options(const PictureOptions& o);
/// RenderOptions with the picture options set by set_picture_options, coloring by the --field of
/// the state (model, x).
RenderOptions picture_render_options(const Model& model, const Eigen::VectorXd& x);

/// Draws the scene at (x, u) into a file staged in `out` for `option`; render errors name `option`.
void stage_picture(OutputTransaction& out, const std::string& option, const std::string& path, const Scene& scene,
                   const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u, const std::string& title);

// ---------------------------------------------------------------------------------------------
// fields_io.cpp: cell fields in the result JSON and the VTU / PVD outputs

using io::json_field_names; ///< the names --fields accepts ("all" last)
/// Parses --fields "energy_density,J,von_mises" (comma list, no duplicates; "all" for every field)
/// into field names in the order given. Throws InputError(option, …) with a did-you-mean.
std::vector<std::string> parse_field_list(const std::string& option, const std::string& text);
/// Throws InputError(option, …) unless `name` is a scalar field, with a did-you-mean.
void check_scalar_field_name(const std::string& option, const std::string& name);
using io::fields_to_json;
using io::write_fields_json;

using io::write_vtu; ///< the VTU of one state (softmanip/io/writers.hpp)
/// Stages `path` in `out` for `option` and writes `data` there with the output table's entry for
/// its extension (io/writers.hpp). A write error is InputError(option, "cannot write \"path\": …");
/// a picture's render error InputError(option, "cannot write \"path\" (…)").
void stage_output(OutputTransaction& out, const std::string& option, const std::string& path, const io::OutputData& data);
/// stage_output of the state (model, x) alone (a .vtu; render's conversion, the last frame of a run).
void stage_state(OutputTransaction& out, const std::string& option, const std::string& path, const Scene& scene,
                 const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u);

/// The frame files of `pvd_path` ("dir/run.pvd" → "dir/run_0000.vtu", …), `count` of them, numbered
/// 0 … count−1 with at least 4 digits.
FrameNames pvd_frame_names(const std::string& pvd_path, std::size_t count);

/// simulate's ParaView time series, written as its frames are computed: the frames and the .pvd
/// listing them are staged in `out` as one series (OutputTransaction::stage_series) and renamed
/// into place by its commit, the .pvd last.
class PvdSeries {
public:
  PvdSeries(OutputTransaction& out, const std::string& option, const std::string& pvd_path, const FrameNames& frames);
  /// Writes the next frame: the VTU of (model, x) at `time`, and its entry in the collection.
  void add(const Model& model, const Eigen::VectorXd& x, double time);
  /// Closes the collection, after the last frame.
  void finish();

private:
  OutputTransaction& out_;
  FrameNames frames_;
  std::optional<Writer> index_;
  std::size_t written_ = 0;
};
/// The --fields names for an output: empty without --fields; InputError("--fields", …) when the
/// output is missing or not JSON (.vtu and .pvd always carry every field) or a name is unknown.
std::vector<std::string> json_fields_for(const std::string& option, const std::string& output,
                                         const std::string& fields);

// ---------------------------------------------------------------------------------------------
// commands.cpp

/// --tolerance and --max-iterations of statics and simulate: Newton's settings.
struct NewtonOptions {
  double tolerance = 0.0;    ///< set from NewtonSettings{} in main
  int max_iterations = 0;    ///< set from NewtonSettings{} in main
};
/// The Newton settings, with the options checked (InputError naming the option).
NewtonSettings newton_settings_from(const NewtonOptions& o);

struct StaticsOptions {
  std::string scene;
  std::string control;
  bool control_given = false;
  std::string output;
  std::string png;
  std::string fields; ///< --fields: cell fields in the JSON result
  NewtonOptions newton;
  int load_steps = 1;
  bool load_steps_given = false; ///< --load-steps: exactly that many steps (else automatic continuation)
  bool embed_scene = false; ///< --embed-scene: the scene in the result instead of a reference to its file
  bool timings = false;     ///< --timings: the run's phases on stderr
};
int run_statics(const StaticsOptions& o);

struct SimulateOptions {
  std::string scene;
  int steps = 0;
  double timestep = 0.0;
  bool timestep_given = false;
  std::string control;
  bool control_given = false;
  std::string keyframes;     ///< --keyframes FILE.json: time-varying controls
  std::string output;
  std::string png;
  std::string fields; ///< --fields: cell fields in every JSON frame
  int every = 1;      ///< --every K: keep every K-th frame (the first and the last always)
  NewtonOptions newton;
  bool embed_scene = false; ///< --embed-scene: the scene in the frames file instead of a reference to it
};
int run_simulate(const SimulateOptions& o);

struct CheckDerivativesOptions {
  std::string scene;
  std::string control;
  bool control_given = false;
  bool json = false;
  double step = 0.0;       ///< ε [length]; 0: automatic (DerivativeCheckSettings::step)
  double tolerance = 1e-5; ///< set from DerivativeCheckSettings{} in main
  unsigned seed = 12345;
};
int run_check_derivatives(const CheckDerivativesOptions& o);

struct RenderCommandOptions {
  std::string input;
  std::string output;
  int width = 1200;
  int height = 700;
  std::string title;
};
int run_render(const RenderCommandOptions& o);

struct MeshCommandOptions {
  std::string scene;
  std::string output; ///< .msh
};
/// Writes the scene's mesh with its groups as an MSH 4.1 ASCII file (gmsh_text, mesh_io.hpp).
int run_mesh(const MeshCommandOptions& o);

// ---------------------------------------------------------------------------------------------
// ik_commands.cpp

/// What to reach, shared by `ik` and `check-gradient`: empty strings / false mean "the scene's".
struct GoalOptions {
  std::string targets;       ///< --targets x1,y1,…: 2 numbers per feature
  bool targets_given = false;
  std::string regularize;    ///< --regularize [W]: the weight as text (a bare flag gives the default)
  bool regularize_given = false;
  std::string regularizer;   ///< --regularizer rigidity|elastic
};

struct IkOptions {
  std::string scene;
  GoalOptions goal;
  std::string method;        ///< empty: the scene's ik.method
  std::string gradient;      ///< empty: the scene's ik.gradient
  int max_iterations = 0;
  bool max_iterations_given = false;
  double tolerance = 0.0;
  bool tolerance_given = false;
  std::string control;
  bool control_given = false;
  std::string output;
  std::string png;
  std::string plot;
  std::string fields; ///< --fields: cell fields in the JSON result
  bool no_continuation = false; ///< --no-continuation: one solve at the given weight
  double max_stretch = 3.0;     ///< --max-stretch: warn when a triangle's principal stretch exceeds it
};
int run_ik(const IkOptions& o);

struct CheckGradientOptions {
  std::string scene;
  GoalOptions goal;
  std::string control;
  bool control_given = false;
  bool json = false;
  double tolerance = 1e-4;   ///< allowed relative error of every path against fd-objective
};
int run_check_gradient(const CheckGradientOptions& o);

} // namespace softmanip::cli
