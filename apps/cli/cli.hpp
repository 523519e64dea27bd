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
///   4  internal error (an unexpected exception: a bug in softmanip)
/// On status 2, 3 or 4 no output file is written: inputs and output paths are validated before
/// solving, and every output is staged in a temporary file and renamed into place only at the end.

#include "softmanip/model.hpp"
#include "softmanip/newton.hpp"
#include "softmanip/render.hpp"
#include "softmanip/controls.hpp"
#include "softmanip/scene.hpp"

#include <Eigen/Core>
#include <chrono>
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
};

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

/// The controls u: `text` parsed as a list of exactly 3H numbers, or the scene's control when
/// `text` is empty (option not given). Throws InputError("--control", …).
Eigen::VectorXd parse_control(const std::string& text, bool given, const Scene& scene);
/// What u holds, for messages about its length: "3 per handle", or the names of its entries.
std::string control_length_text(const Scene& scene);
/// Throws InputError(where, …) naming the first entry of u outside its range.
void check_control_bounds(const std::string& where, const Eigen::VectorXd& u, const Scene& scene);

/// Kinds of output file, by accepted extension.
enum class OutputKind {
  json,    ///< .json
  picture, ///< .png, .svg or .pdf
  mesh,    ///< .msh (Gmsh)
};

/// Checks an output path before any work is done: supported extension (case-insensitive), not a
/// directory, and an existing writable parent directory. Throws InputError(option, …).
void validate_output_path(const std::string& option, const std::string& path, OutputKind kind);
/// Remembers an input file of this run (scene, result, keyframes): validate_output_path and
/// OutputTransaction::stage refuse to write over it (exit 2), so a result never replaces its input.
void note_input(const std::string& path);
/// Throws InputError(option, …) when `path` is (or is a link to) an input noted by note_input.
void require_not_an_input(const std::string& option, const std::string& path);

/// Throws InputError(option_b, …) when two outputs name the same file.
void require_distinct_outputs(const std::string& option_a, const std::string& a, const std::string& option_b,
                              const std::string& b);

/// Lower-case extension of `path` including the dot ("" if none).
std::string extension_of(const std::string& path);

// ---------------------------------------------------------------------------------------------
// json_io.cpp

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
  /// Writes JSON text (write_json_text) to the staged temporary file for `path`. Throws
  /// InputError(option, …).
  void write_json(const std::string& option, const std::string& path, const nlohmann::ordered_json& j);
  /// Writes `text` as it is to the staged temporary file for `path`. Throws InputError(option, …).
  void write_text(const std::string& option, const std::string& path, const std::string& text);
  /// Flushes every staged file to disk (fsync) and renames it into place. Throws
  /// InputError(option, …) if that fails, after undoing the renames already done.
  void commit();

private:
  struct Staged {
    std::string option, path, temporary;
  };
  std::vector<Staged> staged_;
};

/// Pretty-printed JSON with arrays of plain values on one line ("[0.5, 0.25]"), so positions stay
/// one node per line; numbers at full (round-trip) precision; invalid UTF-8 replaced.
std::string json_text(const nlohmann::ordered_json& j);

/// Positions as [[x, y], …] (one pair per node).
nlohmann::ordered_json positions_to_json(const Eigen::VectorXd& x);
nlohmann::ordered_json vector_to_json(const Eigen::VectorXd& v);
/// The scene as a JSON value (scene_to_json parsed back), for embedding under "scene".
nlohmann::ordered_json scene_value(const Scene& scene);

/// True when every entry is finite.
bool all_finite(const Eigen::VectorXd& v);

/// load_scene, with errors about the whole document (empty JSON path) reported at the file name.
/// Notes the scene and its mesh file as inputs (note_input) and prints the scene's warnings on
/// stderr ("softmanip: warning: …").
Scene load_scene_file(const std::string& path_or_default);

/// What `render` draws: a scene with a configuration and controls.
struct LoadedState {
  Scene scene;
  Eigen::VectorXd x; ///< positions; empty means rest positions
  Eigen::VectorXd u; ///< controls
  std::string kind;  ///< "scene", "result" or "frames"
};

/// Reads a scene file (or "default"), a statics result JSON (detected by a "positions" key) or a
/// simulate frames JSON (a "frames" key; the last frame is used). Throws InputError with the
/// JSON path ("/positions/3", "/scene/material/mu", …).
LoadedState load_scene_or_result(const std::string& path);

// ---------------------------------------------------------------------------------------------
// commands.cpp: helpers shared by the subcommands

using Clock = std::chrono::steady_clock;
double milliseconds_since(Clock::time_point start);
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
  bool log = false, rest = false, axes = false, scale_bar = false;
};
/// Parses them (InputError("--range", …)) into the render options every picture of this run uses.
void set_picture_options(const PictureOptions& o);
/// RenderOptions with the picture options set by set_picture_options.
RenderOptions picture_render_options();

/// Draws the scene at (x, u) into a file staged in `out` for `option`; render errors name `option`.
void stage_picture(OutputTransaction& out, const std::string& option, const std::string& path, const Scene& scene,
                   const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u, const std::string& title);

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
  NewtonOptions newton;
  int load_steps = 1;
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
  NewtonOptions newton;
};
int run_simulate(const SimulateOptions& o);

struct CheckDerivativesOptions {
  std::string scene;
  std::string control;
  bool control_given = false;
  bool json = false;
  double step = 1e-6;      ///< set from DerivativeCheckSettings{} in main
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
