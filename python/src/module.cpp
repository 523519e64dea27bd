// softmanip._core: the pybind11 binding of the softmanip library (docs/python.md).
//
// Conventions at the boundary:
//  * positions are (N, 2) float64 arrays (node i in row i), controls 1-D float64 arrays;
//  * every C++ exception is translated: InputError and std::invalid_argument become ValueError
//    (same message as the CLI prints after "softmanip: error: "), a failed solve becomes
//    softmanip.SolveError (softmanip/_errors.py) carrying the last good state;
//  * every solve releases the GIL; a Simulator's own state is guarded by its mutex, taken only
//    after the GIL is released (so a Simulator shared between threads serializes, never deadlocks);
//  * arguments are checked by the library's validate.hpp, the functions the CLI calls, named by
//    their keyword ("timestep: …" where the CLI says "--timestep: …"); arrays must be real
//    (integer or floating dtype: TypeError otherwise), finite and of the documented shape;
//  * a solve started on Python's main thread polls for signals between Newton iterations
//    (NewtonSettings::progress): Ctrl-C raises KeyboardInterrupt within one iteration, and the
//    Simulator keeps the state it had before the call.

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/actuators/controls.hpp"
#include "softmanip/solve/derivative_check.hpp"
#include "softmanip/solve/dynamics.hpp"
#include "softmanip/energy/energy.hpp"
#include "softmanip/energy/fields.hpp"
#include "softmanip/ik/ik.hpp"
#include "softmanip/io/writers.hpp"
#include "softmanip/solve/linear_solver.hpp"
#include "softmanip/energy/material.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/render/render.hpp"
#include "softmanip/core/scene.hpp"
#include "softmanip/core/validate.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;
using namespace softmanip;

PYBIND11_MAKE_OPAQUE(std::vector<softmanip::Handle>)
PYBIND11_MAKE_OPAQUE(std::vector<softmanip::Feature>)
PYBIND11_MAKE_OPAQUE(std::vector<softmanip::Load>)

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// scene.cables, scene.cavities: a live list-like view of the scene's actuators of data type T
/// (Scene::actuators holds every kind in one list). Items are the scene's own data, edited in place.
template <class T> struct KindList {
  Scene* scene;
  std::vector<size_t> positions() const {
    std::vector<size_t> at;
    for (size_t a = 0; a < scene->actuators.size(); ++a)
      if (scene->actuators[a].is<T>()) at.push_back(a);
    return at;
  }
  size_t at(py::ssize_t i) const {
    const std::vector<size_t> p = positions();
    const py::ssize_t n = static_cast<py::ssize_t>(p.size());
    if (i < 0) i += n;
    if (i < 0 || i >= n) throw py::index_error("list index out of range");
    return p[static_cast<size_t>(i)];
  }
  /// Replaces every actuator of this kind by `items` (after the other kinds' actuators).
  void assign(const std::vector<T>& items) const {
    std::vector<ActuatorSpec> kept;
    for (ActuatorSpec& a : scene->actuators)
      if (!a.is<T>()) kept.push_back(std::move(a));
    for (const T& t : items) kept.push_back(t);
    scene->actuators = std::move(kept);
  }
};

template <class T> void bind_kind_list(py::module_& m, const char* name) {
  using L = KindList<T>;
  py::class_<L>(m, name)
      .def("__len__", [](const L& l) { return l.positions().size(); })
      .def("__getitem__", [](const L& l, py::ssize_t i) -> T& { return l.scene->actuators[l.at(i)].template as<T>(); },
           py::return_value_policy::reference_internal)
      .def("__setitem__", [](const L& l, py::ssize_t i, const T& t) { l.scene->actuators[l.at(i)] = t; })
      .def("__delitem__", [](const L& l, py::ssize_t i) {
        l.scene->actuators.erase(l.scene->actuators.begin() + static_cast<std::ptrdiff_t>(l.at(i)));
      })
      .def("append", [](const L& l, const T& t) { l.scene->actuators.push_back(t); })
      .def("clear", [](const L& l) { l.assign({}); })
      .def("__iter__", [](const L& l) {
        py::list items;
        for (size_t a : l.positions()) items.append(py::cast(&l.scene->actuators[a].template as<T>(),
                                                             py::return_value_policy::reference));
        return py::iter(items);
      }, py::keep_alive<0, 1>());
}

/// A Python dict or JSON text as nlohmann JSON (through Python's json module).
nlohmann::json json_of(const py::object& entry) {
  const std::string text =
      py::isinstance<py::str>(entry) ? entry.cast<std::string>() : py::module_::import("json").attr("dumps")(entry).cast<std::string>();
  return nlohmann::json::parse(text);
}

const ActuatorKind& kind_named(const std::string& name) {
  const ActuatorKind* kind = find_actuator_kind(name);
  if (!kind) {
    std::string names;
    for (const ActuatorKind* k : actuator_kinds()) names += (names.empty() ? "" : ", ") + std::string(k->name);
    throw py::value_error("unknown actuator kind '" + name + "'; expected one of: " + names);
  }
  return *kind;
}

// ---- conversions -----------------------------------------------------------------------------

/// A library-owned vector handed to numpy without a copy: the array's base owns the vector.
py::array_t<double> adopt(Eigen::VectorXd&& v, std::vector<py::ssize_t> shape) {
  auto* owned = new Eigen::VectorXd(std::move(v));
  py::capsule base(owned, [](void* p) { delete static_cast<Eigen::VectorXd*>(p); });
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(double);
  for (std::size_t k = shape.size(); k-- > 0;) {
    strides[k] = stride;
    stride *= shape[k];
  }
  return py::array_t<double>(shape, strides, owned->data(), base);
}

py::array_t<double> positions_array(Eigen::VectorXd&& x) {
  const py::ssize_t n = x.size() / 2;
  return adopt(std::move(x), {n, 2});
}

py::array_t<double> vector_array(Eigen::VectorXd&& v) {
  const py::ssize_t n = v.size();
  return adopt(std::move(v), {n});
}

/// A column-major matrix as a Fortran-ordered array, without a copy.
py::array_t<double> matrix_array(Eigen::MatrixXd&& m) {
  auto* owned = new Eigen::MatrixXd(std::move(m));
  py::capsule base(owned, [](void* p) { delete static_cast<Eigen::MatrixXd*>(p); });
  const py::ssize_t rows = owned->rows(), cols = owned->cols();
  return py::array_t<double>({rows, cols}, {py::ssize_t(sizeof(double)), py::ssize_t(sizeof(double)) * rows},
                             owned->data(), base);
}

/// `obj` as a C-ordered float64 array, after checking that it holds real numbers: numpy would
/// cast a complex array by dropping the imaginary part (with a warning only), and read strings,
/// booleans or arbitrary objects as numbers. TypeError naming `what` for such a dtype,
/// ValueError for something that is no array at all (a ragged list).
py::array_t<double, py::array::c_style | py::array::forcecast> real_array(const py::handle& obj, const std::string& what) {
  py::array raw = py::array::ensure(obj);
  if (!raw) throw py::value_error(what + ": expected an array of numbers");
  const char kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    const std::string type = py::str(raw.dtype()).cast<std::string>();
    const std::string why = kind == 'c' ? "complex numbers (the imaginary part would be lost)"
                            : kind == 'b' ? "booleans"
                                          : "a " + type + " array";
    throw py::type_error(what + ": expected real numbers (an integer or floating-point array), got " + why);
  }
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
  if (!a) throw py::value_error(what + ": expected an array of numbers");
  return a;
}

/// Any array-like of 2N finite numbers ((N, 2) or flat) as a stacked configuration (copied).
Eigen::VectorXd to_configuration(const py::handle& obj, int num_nodes, const char* what) {
  auto a = real_array(obj, what);
  const bool pairs = a.ndim() == 2 && a.shape(1) == 2 && a.shape(0) == num_nodes;
  const bool flat = a.ndim() == 1 && a.shape(0) == 2 * num_nodes;
  if (!pairs && !flat) {
    std::ostringstream s;
    s << what << ": expected shape (" << num_nodes << ", 2) or (" << 2 * num_nodes << ",), got (";
    for (py::ssize_t k = 0; k < a.ndim(); ++k) s << (k ? ", " : "") << a.shape(k);
    s << (a.ndim() == 1 ? ",)" : ")");
    throw py::value_error(s.str());
  }
  Eigen::VectorXd x(2 * num_nodes);
  std::copy(a.data(), a.data() + x.size(), x.data());
  check_state(x, num_nodes, what);
  return x;
}

Eigen::VectorXd to_vector(const py::handle& obj, const char* what) {
  auto a = real_array(obj, what);
  if (a.ndim() > 1) throw py::value_error(std::string(what) + ": expected a 1-D array of numbers");
  Eigen::VectorXd v(a.size());
  std::copy(a.data(), a.data() + a.size(), v.data());
  return v;
}

py::tuple range_tuple(const Range& r) {
  auto end = [](double v) -> py::object { return std::isfinite(v) ? py::object(py::float_(v)) : py::object(py::none()); };
  return py::make_tuple(end(r.lower), end(r.upper));
}

Range to_range(const py::object& obj) {
  if (obj.is_none()) return {};
  py::sequence s = obj.cast<py::sequence>();
  if (s.size() != 2) throw py::value_error("a range is (lower, upper); None for an infinite end");
  Range r;
  r.lower = s[0].is_none() ? -kInf : s[0].cast<double>();
  r.upper = s[1].is_none() ? kInf : s[1].cast<double>();
  return r;
}

std::vector<Eigen::Vector2d> to_points(const py::handle& obj, const char* what) {
  auto a = real_array(obj, what);
  if (!((a.ndim() == 2 && a.shape(1) == 2) || (a.ndim() == 1 && a.shape(0) % 2 == 0)))
    throw py::value_error(std::string(what) + ": expected shape (F, 2) or (2F,)");
  std::vector<Eigen::Vector2d> p(static_cast<std::size_t>(a.size() / 2));
  for (std::size_t k = 0; k < p.size(); ++k) p[k] = {a.data()[2 * k], a.data()[2 * k + 1]};
  return p;
}

py::array_t<double> points_array(const std::vector<Eigen::Vector2d>& p) {
  py::array_t<double> a({py::ssize_t(p.size()), py::ssize_t(2)});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t k = 0; k < p.size(); ++k) {
    m(k, 0) = p[k].x();
    m(k, 1) = p[k].y();
  }
  return a;
}

template <typename Enum>
Enum parse_enum(const std::string& what, std::string text, std::initializer_list<Enum> all) {
  for (char& c : text)
    if (c == '_') c = '-';
  Enum e{};
  if (from_string(text, e)) return e;
  std::string names;
  for (Enum v : all) { // appends only: GCC 12 flags "…" + std::string(…) (an insert) as an overflow
    if (!names.empty()) names += ", ";
    names += to_string(v);
  }
  throw py::value_error("unknown " + what + " '" + text + "'; expected one of: " + names);
}

constexpr std::initializer_list<GradientPath> kPaths = {GradientPath::fd_objective, GradientPath::fd_pieces,
                                                        GradientPath::analytic_dOdx, GradientPath::solve_dxdu,
                                                        GradientPath::analytic,     GradientPath::adjoint};
constexpr std::initializer_list<IkMethod> kMethods = {IkMethod::gauss_newton, IkMethod::gradient_descent,
                                                      IkMethod::lbfgs};
constexpr std::initializer_list<RegularizerKind> kKinds = {RegularizerKind::rigidity, RegularizerKind::elastic};

bool all_finite(const Eigen::VectorXd& v) { return v.allFinite(); }

py::dict report_dict(const NewtonReport& r) {
  py::dict d;
  d["converged"] = r.converged;
  d["iterations"] = r.iterations;
  d["gradient_norm"] = r.gradient_norm;
  d["energy"] = r.energy;
  d["force_scale"] = r.force_scale;
  d["factorizations"] = r.factorizations;
  d["last_shift"] = r.last_shift;
  d["gradient_norms"] = r.gradient_norms;
  d["message"] = r.message;
  return d;
}

/// Raises softmanip.SolveError(message, positions=…, report=…, **extra). Needs the GIL.
[[noreturn]] void raise_solve_error(const std::string& message, Eigen::VectorXd last_good, py::dict report,
                                    py::dict extra = py::dict()) {
  py::object cls = py::module_::import("softmanip._errors").attr("SolveError");
  extra["positions"] = positions_array(std::move(last_good));
  extra["report"] = report;
  py::object e = cls(message, **extra);
  PyErr_SetObject(cls.ptr(), e.ptr());
  throw py::error_already_set();
}

// ---- Ctrl-C ----------------------------------------------------------------------------------

/// Thrown by the signal poll when a Python signal handler raised (KeyboardInterrupt for Ctrl-C);
/// the Python exception is pending in the thread's state. Not a std::exception: nothing in the
/// library or in this module's catch clauses for solver errors takes it for a failed solve.
struct PythonSignal {};

/// Python's main thread (threading.main_thread().ident), the only one that runs signal handlers.
unsigned long g_main_thread = 0;

/// Runs the pending signal handlers (PyErr_CheckSignals) when called on `caller`, the thread that
/// started the solve; throws PythonSignal if one raised. The library calls the hook only on the
/// solving thread, between iterations; the check on the thread keeps any other caller (a worker
/// thread) from touching the interpreter. Takes the GIL for the moment of the check.
void poll_signals(std::thread::id caller) {
  if (std::this_thread::get_id() != caller) return;
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() != 0) throw PythonSignal{};
}

/// `base` with a progress hook that polls for signals, when called (with the GIL) on Python's
/// main thread; `base` itself on any other thread (where Python delivers no signals, and where a
/// GIL round trip per iteration would only slow parallel solves down).
NewtonSettings interruptible(const NewtonSettings& base) {
  if (PyThread_get_thread_ident() != g_main_thread) return base;
  NewtonSettings s = base;
  s.progress = [caller = std::this_thread::get_id(), previous = base.progress](const NewtonProgress& p) {
    if (previous) previous(p);
    poll_signals(caller);
  };
  return s;
}

/// Runs work() with the GIL released; a signal (PythonSignal) is raised as the Python exception
/// its handler set, once the GIL is back. work() takes the Simulator's lock itself.
template <class Work>
void without_gil(const Work& work) {
  bool signalled = false;
  {
    py::gil_scoped_release nogil;
    try {
      work();
    } catch (const PythonSignal&) {
      signalled = true;
    }
  }
  if (signalled) throw py::error_already_set();
}

// ---- the simulator ---------------------------------------------------------------------------

Model validated_model(const Scene& scene) {
  validate_scene(scene);
  return build_model(scene);
}

/// Statics result: small, immutable; `positions` is a view of memory the result owns.
struct StaticsResult {
  py::array_t<double> positions;
  py::array_t<double> control;
  bool converged = false;
  int iterations = 0;
  double energy = 0, gradient_norm = 0, force_scale = 0;
  int factorizations = 0;
  int load_steps = 1; ///< automatic load steps when one solve stalled far from equilibrium, else 1
  std::string message;
  py::object simulator;
};

struct Simulator {
  explicit Simulator(const Scene& s) : scene(s), model(validated_model(scene)), ws(model), x_last(model.rest) {}

  Scene scene;
  Model model;
  StaticsWorkspace ws;
  Eigen::VectorXd x_last; ///< the last equilibrium (warm start)
  NewtonSettings newton;
  bool warm_start = true;
  std::mutex mutex;

  int n() const { return model.num_nodes; }

  /// u from None (the scene's control) or an array-like, checked as the CLI's --control
  /// (check_control: length, finite, bounds, scale).
  Eigen::VectorXd control(const py::object& u, const char* where = "u") const {
    if (u.is_none()) return scene.control;
    Eigen::VectorXd v = to_vector(u, where);
    check_control(scene, v, where);
    return v;
  }

  /// The targets, checked as the CLI's --targets (check_targets: count, finite, scale); the
  /// scene's own at "/targets".
  IkTargets goal(const py::object& targets) const {
    IkTargets g{scene.features, scene.targets};
    if (!targets.is_none()) {
      auto a = real_array(targets, "targets");
      if (!((a.ndim() == 2 && a.shape(1) == 2) || a.ndim() == 1))
        throw py::value_error("targets: expected shape (F, 2) or (2F,)");
      const Eigen::VectorXd flat = Eigen::Map<const Eigen::VectorXd>(a.data(), a.size());
      check_targets(scene, flat, "targets");
      g.targets = to_points(a, "targets");
    } else {
      Eigen::VectorXd flat(2 * static_cast<Eigen::Index>(g.targets.size()));
      for (std::size_t f = 0; f < g.targets.size(); ++f) flat.segment<2>(2 * static_cast<Eigen::Index>(f)) = g.targets[f];
      check_targets(scene, flat, "/targets");
    }
    return g;
  }

  RegularizerSettings regularizer(const py::object& regularize, const py::object& kind) const {
    RegularizerSettings r = scene.ik.regularizer;
    if (!kind.is_none()) r.kind = parse_enum("regularizer", kind.cast<std::string>(), kKinds);
    if (py::isinstance<py::bool_>(regularize)) {
      r.weight = regularize.cast<bool>() ? kDefaultRegularizerWeight : 0.0;
    } else if (!regularize.is_none()) {
      r.weight = regularize.cast<double>();
      check_regularizer_weight("regularize", r.weight);
    }
    return r;
  }

  Eigen::VectorXd start() const { return warm_start ? x_last : model.rest; }

  /// The equilibrium at u with the factorization at x* in ws. Call with the mutex held, GIL released.
  Equilibrium equilibrium(const Eigen::VectorXd& u, const NewtonSettings& settings) {
    Equilibrium eq = solve_equilibrium(model, u, start(), ws, settings);
    if (eq.ok && all_finite(eq.x)) x_last = eq.x;
    return eq;
  }
};

/// "statics: <why>" for a failed equilibrium (its message may already say "statics failed: ").
std::string equilibrium_failure(const Equilibrium& eq) {
  const std::string prefix = "statics failed: ";
  const std::string& m = eq.message;
  return "statics: " + (m.rfind(prefix, 0) == 0 ? m.substr(prefix.size()) : m);
}

/// Solves the equilibrium at u and runs work(eq) on it (its factorization is in s.ws), under the
/// Simulator's lock with the GIL released; raises SolveError, with the last good state, if statics
/// fails. work does not run then.
template <class Work>
Equilibrium with_equilibrium(Simulator& s, const Eigen::VectorXd& u, const Work& work) {
  check_statics_held(s.scene); // a body nothing holds has no equilibrium: say so, as the CLI does
  Equilibrium eq;
  Eigen::VectorXd last;
  const NewtonSettings settings = interruptible(s.newton);
  without_gil([&] {
    std::lock_guard<std::mutex> lock(s.mutex);
    last = s.start();
    eq = s.equilibrium(u, settings);
    if (eq.ok && all_finite(eq.x)) work(eq, settings);
  });
  if (!eq.ok || !all_finite(eq.x)) raise_solve_error(equilibrium_failure(eq), std::move(last), report_dict(eq.report));
  return eq;
}

/// Solves the equilibrium at u with the GIL released; raises SolveError if it fails.
Equilibrium equilibrium_or_raise(Simulator& s, const Eigen::VectorXd& u) {
  return with_equilibrium(s, u, [](const Equilibrium&, const NewtonSettings&) {});
}

py::object statics(py::object self, const py::object& u_obj, const py::object& x0, bool warm_start) {
  Simulator& s = self.cast<Simulator&>();
  check_statics_held(s.scene);
  const Eigen::VectorXd u = s.control(u_obj);
  std::optional<Eigen::VectorXd> given;
  if (!x0.is_none()) given = to_configuration(x0, s.n(), "x0");
  Eigen::VectorXd x, last;
  NewtonReport r;
  SteppedStatics stepped;
  bool ok = false;
  const NewtonSettings settings = interruptible(s.newton);
  without_gil([&] {
    std::lock_guard<std::mutex> lock(s.mutex);
    x = given ? *given : (warm_start && s.warm_start ? s.x_last : s.model.rest);
    last = x;
    // The CLI's statics: automatic load steps when one solve stalls far from equilibrium.
    stepped = solve_statics_continued(s.model, u, x, s.ws, settings);
    r = stepped.steps.back();
    r.iterations = stepped.iterations;
    if (stepped.automatic) r.message = stepped.message;
    ok = stepped.converged && all_finite(x) && std::isfinite(r.energy) && std::isfinite(r.gradient_norm);
    if (ok) s.x_last = x;
  });
  if (!ok) {
    std::string why = r.message.empty() ? "did not converge (after " + std::to_string(r.iterations) + " Newton iterations)"
                                        : r.message;
    if (stepped.converged) why = "the solver returned non-finite values";
    raise_solve_error("statics: " + why, std::move(last), report_dict(r));
  }
  auto* result = new StaticsResult;
  result->positions = positions_array(std::move(x));
  result->control = vector_array(Eigen::VectorXd(u));
  result->converged = r.converged;
  result->iterations = r.iterations;
  result->energy = r.energy;
  result->gradient_norm = r.gradient_norm;
  result->force_scale = r.force_scale;
  result->factorizations = r.factorizations;
  result->load_steps = stepped.automatic ? static_cast<int>(stepped.steps.size()) : 1;
  result->message = std::move(r.message);
  result->simulator = std::move(self);
  return py::cast(result, py::return_value_policy::take_ownership);
}

/// Implicit Euler over the rows of U (one control per step). Frames go straight into the array.
py::dict simulate(Simulator& s, const py::object& U_obj, double h, const py::object& x0, const py::object& v0) {
  auto U = real_array(U_obj, "u");
  if (U.ndim() != 2 || U.shape(1) != s.model.num_controls())
    throw py::value_error("controls per step: expected shape (steps, " + std::to_string(s.model.num_controls()) + ")");
  const py::ssize_t steps = U.shape(0);
  if (steps < 1) throw InputError("steps", "must be at least 1");
  check_timestep(s.scene, h, "timestep");
  std::vector<Eigen::VectorXd> controls(static_cast<std::size_t>(steps));
  for (py::ssize_t k = 0; k < steps; ++k) {
    py::array_t<double> row({U.shape(1)});
    std::copy(U.data(k, 0), U.data(k, 0) + U.shape(1), row.mutable_data());
    controls[static_cast<std::size_t>(k)] = s.control(row, "u(t)");
  }
  DynamicsState state = rest_state(s.model);
  if (!x0.is_none()) state.x = to_configuration(x0, s.n(), "x0");
  if (!v0.is_none()) {
    state.v = to_configuration(v0, s.n(), "v0");
    check_velocities(s.scene, state.v, "v0");
  }
  const py::ssize_t n = s.n();
  py::array_t<double> frames({steps + 1, n, py::ssize_t(2)});
  py::array_t<int> iterations({steps});
  double* out = frames.mutable_data();
  int* its = iterations.mutable_data();
  std::copy(state.x.data(), state.x.data() + 2 * n, out);
  NewtonReport failed;
  py::ssize_t failed_step = 0;
  const NewtonSettings settings = interruptible(s.newton);
  const bool polled = static_cast<bool>(settings.progress) && !s.newton.progress;
  const std::thread::id caller = std::this_thread::get_id();
  without_gil([&] {
    std::lock_guard<std::mutex> lock(s.mutex);
    for (py::ssize_t k = 1; k <= steps; ++k) {
      if (polled) poll_signals(caller); // also between steps: a step at rest takes no iteration
      const NewtonReport r = step_implicit_euler(s.model, controls[static_cast<std::size_t>(k - 1)], h, state, s.ws, settings);
      if (!r.converged || !all_finite(state.x) || !all_finite(state.v)) {
        failed = r;
        failed_step = k;
        break;
      }
      its[k - 1] = r.iterations;
      std::copy(state.x.data(), state.x.data() + 2 * n, out + k * 2 * n);
    }
  });
  if (failed_step) {
    py::dict extra;
    extra["step"] = failed_step;
    extra["velocities"] = positions_array(Eigen::VectorXd(state.v));
    extra["frames"] = frames[py::slice(0, failed_step, 1)];
    raise_solve_error("step " + std::to_string(failed_step) + ": " +
                          (failed.message.empty() ? std::string("did not converge") : failed.message),
                      std::move(state.x), report_dict(failed), extra);
  }
  py::dict d;
  d["frames"] = frames;
  d["iterations"] = iterations;
  d["kinetic_energy"] = kinetic_energy(s.model, state.v);
  d["velocities"] = positions_array(std::move(state.v));
  return d;
}

py::array_t<double> objective_gradient(Simulator& s, const py::object& u_obj, const py::object& targets,
                                       const std::string& path_name, const py::object& regularize,
                                       const py::object& kind, std::optional<double> fd_step) {
  const Eigen::VectorXd u = s.control(u_obj);
  const IkTargets goal = s.goal(targets);
  const RegularizerSettings reg = s.regularizer(regularize, kind);
  const GradientPath path = parse_enum("gradient path", path_name, kPaths);
  if (!gradient_path_supported(s.model, path))
    throw py::value_error(std::string("gradient path ") + to_string(path) +
                          " differentiates the pin springs and is not available with exact pins");
  const double step = fd_step ? *fd_step : s.scene.ik.fd_step;
  check_positive_finite("fd_step", step);
  Eigen::VectorXd g;
  std::string failure;
  const Equilibrium eq = with_equilibrium(s, u, [&](const Equilibrium& eq, const NewtonSettings& settings) {
    const GradientContext ctx{s.model, goal, reg, reg.weight, eq, s.ws, settings, step};
    try {
      g = objective_gradient_u(ctx, path);
    } catch (const std::runtime_error& e) {
      failure = std::string("gradient ") + to_string(path) + ": " + e.what();
    }
  });
  if (!failure.empty()) raise_solve_error(failure, Eigen::VectorXd(eq.x), report_dict(eq.report));
  return vector_array(std::move(g));
}

py::tuple objective(Simulator& s, const py::object& u_obj, const py::object& targets, const py::object& regularize,
                    const py::object& kind) {
  const Eigen::VectorXd u = s.control(u_obj);
  const IkTargets goal = s.goal(targets);
  const RegularizerSettings reg = s.regularizer(regularize, kind);
  Equilibrium eq = equilibrium_or_raise(s, u);
  const double value = objective_value(s.model, goal, reg, reg.weight, eq.x);
  return py::make_tuple(value, positions_array(std::move(eq.x)));
}

py::array_t<double> dxdu(Simulator& s, const py::object& u_obj) {
  const Eigen::VectorXd u = s.control(u_obj);
  const IkTargets goal{s.scene.features, s.scene.targets};
  const RegularizerSettings reg;
  Eigen::MatrixXd J;
  with_equilibrium(s, u, [&](const Equilibrium& eq, const NewtonSettings& settings) {
    const GradientContext ctx{s.model, goal, reg, 0.0, eq, s.ws, settings, s.scene.ik.fd_step};
    J = equilibrium_jacobian(ctx);
  });
  return matrix_array(std::move(J));
}

unsigned terms_from(const py::object& terms) {
  if (terms.is_none()) return term_elastic | term_pins | term_external | term_actuators;
  unsigned t = 0;
  for (const py::handle& item : terms.cast<py::iterable>()) {
    const std::string name = item.cast<std::string>();
    bool found = false;
    for (EnergyTerm e : {term_elastic, term_pins, term_external, term_actuators})
      if (name == term_name(e)) {
        t |= e;
        found = true;
      }
    if (!found)
      throw py::value_error("unknown energy term '" + name + "'; expected some of: elastic, pins, external, actuators");
  }
  return t;
}

double energy_value(Simulator& s, const py::object& x_obj, const py::object& u_obj, const py::object& terms) {
  const Eigen::VectorXd x = to_configuration(x_obj, s.n(), "x");
  const Eigen::VectorXd u = s.control(u_obj);
  const unsigned t = terms_from(terms);
  py::gil_scoped_release nogil;
  std::lock_guard<std::mutex> lock(s.mutex);
  return Energy(s.model, s.ws.layout, u, nullptr, t).value(x);
}

py::array_t<double> energy_gradient(Simulator& s, const py::object& x_obj, const py::object& u_obj,
                                    const py::object& terms) {
  const Eigen::VectorXd x = to_configuration(x_obj, s.n(), "x");
  const Eigen::VectorXd u = s.control(u_obj);
  const unsigned t = terms_from(terms);
  Eigen::VectorXd g;
  {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(s.mutex);
    Energy(s.model, s.ws.layout, u, nullptr, t).gradient(x, g);
  }
  return vector_array(std::move(g));
}

/// The lower triangle (CSC) as (data, indices, indptr); copied out of the assembled matrix.
py::tuple energy_hessian(Simulator& s, const py::object& x_obj, const py::object& u_obj, bool project_psd,
                         const py::object& terms) {
  const Eigen::VectorXd x = to_configuration(x_obj, s.n(), "x");
  const Eigen::VectorXd u = s.control(u_obj);
  const unsigned t = terms_from(terms);
  Eigen::SparseMatrix<double> H;
  {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(s.mutex);
    H = s.ws.layout.matrix;
    Energy(s.model, s.ws.layout, u, nullptr, t).hessian(x, H, project_psd);
  }
  H.makeCompressed();
  const py::ssize_t nnz = H.nonZeros(), cols = H.cols();
  py::array_t<double> data(nnz);
  py::array_t<int> indices(nnz), indptr(cols + 1);
  std::copy(H.valuePtr(), H.valuePtr() + nnz, data.mutable_data());
  std::copy(H.innerIndexPtr(), H.innerIndexPtr() + nnz, indices.mutable_data());
  std::copy(H.outerIndexPtr(), H.outerIndexPtr() + cols + 1, indptr.mutable_data());
  return py::make_tuple(data, indices, indptr);
}

py::list derivative_checks(Simulator& s, const py::object& x_obj, const py::object& u_obj, double step,
                           double tolerance, int max_dofs, const py::object& terms) {
  const Eigen::VectorXd x = x_obj.is_none() ? s.model.rest : to_configuration(x_obj, s.n(), "x");
  const Eigen::VectorXd u = s.control(u_obj);
  const unsigned t = terms_from(terms);
  if (step != 0.0) check_positive_finite("step", step); // 0: None, automatic
  check_positive_finite("tolerance", tolerance);
  check_positive_count("max_dofs", max_dofs);
  DerivativeCheckSettings settings;
  settings.step = step;
  settings.tolerance = tolerance;
  settings.max_dofs = max_dofs;
  std::vector<DerivativeCheck> checks;
  {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(s.mutex);
    checks = check_derivatives(Energy(s.model, s.ws.layout, u, nullptr, t), x, settings);
  }
  py::list out;
  for (const DerivativeCheck& c : checks) {
    py::dict d;
    d["term"] = c.term;
    d["gradient_abs_error"] = c.gradient_abs_error;
    d["gradient_rel_error"] = c.gradient_rel_error;
    d["hessian_abs_error"] = c.hessian_abs_error;
    d["hessian_rel_error"] = c.hessian_rel_error;
    d["control_checked"] = c.control_checked;
    d["control_abs_error"] = c.control_checked ? py::object(py::float_(c.control_abs_error)) : py::object(py::none());
    d["control_rel_error"] = c.control_checked ? py::object(py::float_(c.control_rel_error)) : py::object(py::none());
    d["passed"] = c.passed && std::isfinite(c.gradient_rel_error) && std::isfinite(c.hessian_rel_error);
    out.append(d);
  }
  return out;
}

py::dict ik(Simulator& s, const py::object& targets, const py::object& method, const py::object& gradient,
            const py::object& regularize, const py::object& kind, const py::object& max_iterations,
            const py::object& tolerance, const py::object& u0_obj, const py::object& x0_obj,
            const py::object& continuation) {
  if (s.scene.features.empty()) throw InputError("features", "scene has no features to manipulate");
  check_statics_held(s.scene);
  IkSettings settings = s.scene.ik;
  if (!method.is_none()) settings.method = parse_enum("method", method.cast<std::string>(), kMethods);
  if (!gradient.is_none()) settings.gradient = parse_enum("gradient path", gradient.cast<std::string>(), kPaths);
  settings.regularizer = s.regularizer(regularize, kind);
  if (!continuation.is_none()) settings.regularizer.continuation = continuation.cast<bool>();
  if (!max_iterations.is_none()) {
    const long long n = max_iterations.cast<long long>();
    check_positive_count("max_iterations", n);
    settings.max_iterations = static_cast<int>(std::min<long long>(n, std::numeric_limits<int>::max()));
  }
  if (!tolerance.is_none()) {
    settings.tolerance = tolerance.cast<double>();
    check_positive_finite("tolerance", settings.tolerance);
  }
  if (settings.method == IkMethod::gauss_newton && settings.regularizer.kind == RegularizerKind::elastic &&
      settings.regularizer.weight > 0.0)
    throw InputError("regularizer", "the elastic regularizer is not a least-squares term, so gauss-newton cannot use "
                                    "it; use method='lbfgs' or 'gradient-descent', or regularizer='rigidity'");
  if (!gradient_path_supported(s.model, settings.gradient))
    throw InputError("gradient", std::string("gradient path ") + to_string(settings.gradient) +
                                     " is not available with exact pins");
  const IkTargets goal = s.goal(targets);
  const Eigen::VectorXd u0 = s.control(u0_obj, "u0");
  const Eigen::VectorXd x0 = x0_obj.is_none() ? s.model.rest : to_configuration(x0_obj, s.n(), "x0");
  IkResult r;
  double time_ms = 0.0;
  std::string invalid, failed;
  const NewtonSettings newton = interruptible(s.newton);
  without_gil([&] {
    std::lock_guard<std::mutex> lock(s.mutex);
    try {
      const auto start = std::chrono::steady_clock::now();
      r = solve_ik(s.model, goal, settings, u0, x0, newton);
      time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      if (all_finite(r.x)) s.x_last = r.x;
    } catch (const std::invalid_argument& e) {
      invalid = e.what();
    } catch (const InputError& e) {
      invalid = e.what();
    } catch (const std::runtime_error& e) {
      failed = e.what();
    }
  });
  if (!invalid.empty()) throw py::value_error(invalid);
  if (!failed.empty()) raise_solve_error("ik: " + failed, Eigen::VectorXd(x0), py::dict());
  py::dict d;
  py::list history, detail;
  for (const IkIteration& it : r.history) {
    history.append(it.objective);
    py::dict row;
    row["objective"] = it.objective;
    row["target_objective"] = it.target_objective;
    row["step_norm"] = it.step_norm;
    row["weight"] = it.weight;
    row["damping"] = it.damping;
    row["statics_solves"] = it.statics_solves;
    row["newton_iterations"] = it.newton_iterations;
    detail.append(row);
  }
  py::list bounds;
  for (const ActiveBound& b : r.active_bounds) {
    py::dict row;
    row["control"] = b.control;
    row["name"] = s.model.controls.specs[static_cast<std::size_t>(b.control)].name;
    row["bound"] = b.side < 0 ? "lower" : "upper";
    row["value"] = b.value;
    bounds.append(row);
  }
  const RigidFit fit = rigid_fit(s.model, r.x);
  std::vector<Eigen::Vector2d> features;
  for (const Feature& f : goal.features) features.push_back(f.position(r.x));
  d["control"] = vector_array(std::move(r.u));
  d["positions"] = positions_array(std::move(r.x));
  d["objective"] = r.objective;
  d["max_feature_error"] = r.max_feature_error;
  d["converged"] = r.converged;
  d["reachable"] = r.reachable;
  d["iterations"] = r.iterations;
  d["history"] = history;
  d["history_detail"] = detail;
  d["active_bounds"] = bounds;
  d["message"] = r.message;
  d["method"] = to_string(settings.method);
  d["gradient"] = to_string(settings.gradient);
  d["regularizer"] = py::dict(py::arg("kind") = to_string(settings.regularizer.kind),
                              py::arg("weight") = settings.regularizer.weight,
                              py::arg("continuation") = settings.regularizer.continuation);
  d["features"] = points_array(features);
  d["targets"] = points_array(goal.targets);
  d["rigid_fit"] = py::dict(py::arg("angle") = fit.angle, py::arg("rms") = std::sqrt(fit.mean_square));
  d["time_ms"] = time_ms;
  d["initial_statics"] = r.start_note;
  // The rest of the settings, so that IkResult.write records the run as the CLI does.
  d["settings"] = py::dict(py::arg("max_iterations") = settings.max_iterations, py::arg("tolerance") = settings.tolerance,
                           py::arg("fd_step") = settings.fd_step,
                           py::arg("continuation_factor") = settings.regularizer.continuation_factor,
                           py::arg("continuation_stages") = settings.regularizer.continuation_stages);
  return d;
}

// ---- result.write(path): the library's output table (softmanip/io/writers.hpp) -------------------

/// Writes `d` (its content and data set by the caller) for the simulator's scene and model.
void write_output(const Simulator& s, const std::string& path, io::OutputData& d) {
  d.scene = d.scene ? d.scene : &s.scene;
  d.model = &s.model;
  py::gil_scoped_release nogil;
  io::write_output(path, d);
}

void write_statics(const StaticsResult& r, const std::string& path) {
  const Simulator& s = r.simulator.cast<const Simulator&>();
  io::OutputData d;
  d.content = io::equilibrium;
  d.x = to_configuration(r.positions, s.model.num_nodes, "positions");
  d.u = to_vector(r.control, "control");
  d.summary["energy"] = r.energy;
  d.summary["converged"] = r.converged;
  d.summary["iterations"] = r.iterations;
  d.summary["gradient_norm"] = r.gradient_norm;
  d.summary["force_scale"] = r.force_scale;
  d.summary["message"] = r.message;
  d.summary["load_steps"] = r.load_steps;
  write_output(s, path, d);
}

/// A SimulationResult's frames: frame k at times[k]; controls (steps, m), step k's control
/// belonging to frame k + 1. Constant controls are written once, as the CLI does.
void write_series(const Simulator& s, const std::string& path, const py::object& times_obj, const py::object& frames_obj,
                  const py::object& controls_obj, double timestep) {
  const Eigen::VectorXd times = to_vector(times_obj, "times");
  auto frames = real_array(frames_obj, "frames");
  auto U = real_array(controls_obj, "controls");
  const int n = s.model.num_nodes;
  if (frames.ndim() != 3 || frames.shape(0) != times.size() || frames.shape(1) != n || frames.shape(2) != 2)
    throw InputError("frames", "expected shape (" + std::to_string(times.size()) + ", " + std::to_string(n) + ", 2)");
  if (U.ndim() != 2 || U.shape(0) + 1 != times.size())
    throw InputError("controls", "expected one row per step (" + std::to_string(times.size() - 1) + ")");
  io::TimeSeries series;
  series.timestep = timestep;
  bool constant = true;
  const Eigen::Index m = U.shape(1);
  const auto row = [&](py::ssize_t k) { return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(U.data(k, 0), m)); };
  for (py::ssize_t k = 1; k < U.shape(0); ++k) constant = constant && row(k) == row(0);
  for (py::ssize_t k = 0; k < frames.shape(0); ++k) {
    series.times.push_back(times[k]);
    series.positions.emplace_back(Eigen::Map<const Eigen::VectorXd>(frames.data(k, 0, 0), 2 * n));
    if (!constant) series.controls.push_back(row(k == 0 ? 0 : k - 1));
  }
  io::OutputData d;
  d.content = io::time_series;
  d.series = &series;
  d.x = series.positions.back();
  d.u = row(U.shape(0) - 1);
  write_output(s, path, d);
}

/// An IkResult (the Python object): the IK result record of the library (io::ik_result_json).
void write_ik(const Simulator& s, const std::string& path, const py::object& r) {
  IkResult result;
  result.u = to_vector(r.attr("control"), "control");
  result.x = to_configuration(r.attr("positions"), s.model.num_nodes, "positions");
  result.objective = r.attr("objective").cast<double>();
  result.max_feature_error = r.attr("max_feature_error").cast<double>();
  result.converged = r.attr("converged").cast<bool>();
  result.reachable = r.attr("reachable").cast<bool>();
  result.iterations = r.attr("iterations").cast<int>();
  result.message = r.attr("message").cast<std::string>();
  result.start_note = r.attr("initial_statics").cast<std::string>();
  for (const py::handle row : r.attr("history_detail")) {
    IkIteration it;
    it.objective = row["objective"].cast<double>();
    it.target_objective = row["target_objective"].cast<double>();
    it.step_norm = row["step_norm"].cast<double>();
    it.weight = row["weight"].cast<double>();
    it.damping = row["damping"].cast<double>();
    it.statics_solves = row["statics_solves"].cast<int>();
    it.newton_iterations = row["newton_iterations"].cast<int>();
    result.history.push_back(it);
  }
  for (const py::handle row : r.attr("active_bounds"))
    result.active_bounds.push_back({row["control"].cast<int>(), row["bound"].cast<std::string>() == "lower" ? -1 : 1,
                                    row["value"].cast<double>()});
  io::IkRecord record;
  const py::dict reg = r.attr("regularizer");
  const py::dict settings = r.attr("settings");
  from_string(r.attr("method").cast<std::string>(), record.settings.method);
  from_string(r.attr("gradient").cast<std::string>(), record.settings.gradient);
  from_string(reg["kind"].cast<std::string>(), record.settings.regularizer.kind);
  record.settings.regularizer.weight = reg["weight"].cast<double>();
  record.settings.regularizer.continuation = reg["continuation"].cast<bool>();
  if (!settings.empty()) {
    record.settings.max_iterations = settings["max_iterations"].cast<int>();
    record.settings.tolerance = settings["tolerance"].cast<double>();
    record.settings.fd_step = settings["fd_step"].cast<double>();
    record.settings.regularizer.continuation_factor = settings["continuation_factor"].cast<double>();
    record.settings.regularizer.continuation_stages = settings["continuation_stages"].cast<int>();
  }
  record.time_ms = r.attr("time_ms").cast<double>();
  // The scene as solved, as the CLI records it: its targets and IK settings those of this run.
  Scene scene = s.scene;
  scene.targets.clear();
  const auto t = real_array(r.attr("targets"), "targets");
  for (py::ssize_t k = 0; k + 1 < t.size(); k += 2) scene.targets.emplace_back(t.data()[k], t.data()[k + 1]);
  scene.ik = record.settings;
  record.scene = &scene;
  record.model = &s.model;
  record.result = &result;
  io::OutputData d;
  d.content = io::ik_result;
  d.scene = &scene;
  d.x = result.x;
  d.u = result.u;
  d.ik = &record;
  write_output(s, path, d);
}

void render(Simulator& s, const py::object& x_obj, const py::object& u_obj, const std::string& path,
            const std::string& title, int width, int height) {
  const Eigen::VectorXd x = x_obj.is_none() ? s.model.rest : to_configuration(x_obj, s.n(), "positions");
  const Eigen::VectorXd u = s.control(u_obj);
  if (width < 1 || width > 20000) throw InputError("width", "must be between 1 and 20000");
  if (height < 1 || height > 20000) throw InputError("height", "must be between 1 and 20000");
  RenderOptions ro;
  ro.width = width;
  ro.height = height;
  ro.title = title;
  py::gil_scoped_release nogil;
  render_scene(s.scene, s.model, x, u, path, ro);
}

/// Seconds per solve_statics call, timed in C++ over `repeats` warm-started calls at u (the
/// baseline of bench/python_overhead.py). Does not change the warm start.
double time_statics(Simulator& s, const py::object& u_obj, int repeats) {
  const Eigen::VectorXd u = s.control(u_obj);
  check_positive_count("repeats", repeats);
  py::gil_scoped_release nogil;
  std::lock_guard<std::mutex> lock(s.mutex);
  Eigen::VectorXd x = s.x_last;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < repeats; ++k) {
    x = s.x_last;
    solve_statics(s.model, u, x, s.ws, s.newton);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / repeats;
}

// ---- scene helpers ---------------------------------------------------------------------------

Scene load_scene_py(const std::string& path) {
  try {
    return load_scene(path);
  } catch (const InputError& e) {
    if (!e.path.empty()) throw;
    const std::string what = e.what(), prefix = e.path + ": ";
    throw InputError(path, what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
  }
}

Handle make_handle(const std::vector<int>& nodes, const py::object& center, bool fixed, const py::object& x_range,
                   const py::object& y_range, const py::object& angle_range) {
  Handle h;
  h.nodes = nodes;
  h.center = center.is_none() ? Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()) : center.cast<Eigen::Vector2d>();
  h.fixed = fixed;
  h.x_range = to_range(x_range);
  h.y_range = to_range(y_range);
  h.angle_range = to_range(angle_range);
  return h;
}

/// Fills handle centers left as NaN (Handle(nodes) without a center) with the nodes' rest centroid.
void complete_handles(Scene& scene) {
  for (Handle& h : scene.handles) {
    if (h.center.allFinite() || h.nodes.empty()) continue;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (int i : h.nodes) {
      if (i < 0 || i >= scene.mesh.num_nodes()) return; // validate_scene names the bad index
      c += node(scene.mesh.rest, i);
    }
    h.center = c / static_cast<double>(h.nodes.size());
  }
}

Feature make_feature(const py::object& node_obj, const py::object& nodes, const py::object& weights) {
  Feature f;
  if (!node_obj.is_none()) {
    const int i = node_obj.cast<int>();
    f.nodes = {i, i, i};
    f.weights = {1.0, 0.0, 0.0};
  } else if (!nodes.is_none()) {
    f.nodes = nodes.cast<std::array<int, 3>>();
    f.weights = weights.is_none() ? Eigen::Vector3d(1.0 / 3, 1.0 / 3, 1.0 / 3) : weights.cast<Eigen::Vector3d>();
  } else {
    throw py::value_error("Feature: give node=i, or nodes=(a, b, c) with barycentric weights");
  }
  return f;
}

py::array_t<double> rest_positions(const Mesh& mesh) { return positions_array(Eigen::VectorXd(mesh.rest)); }

py::array_t<int> triangle_array(const std::vector<std::array<int, 3>>& triangles) {
  py::array_t<int> a({py::ssize_t(triangles.size()), py::ssize_t(3)});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) m(t, k) = triangles[t][k];
  return a;
}

} // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "softmanip's C++ core (use the package softmanip, which wraps it)";
  g_main_thread = py::module_::import("threading").attr("main_thread")().attr("ident").cast<unsigned long>();

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::WriteError& e) { // an output that could not be written: the path and why
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const OutOfMemoryError& e) { // the factorization ran out: say how much it needs
      PyErr_SetString(PyExc_MemoryError, e.what());
    }
  });

  m.def("output_formats", [] {
    py::list formats;
    for (const io::OutputFormat& f : io::output_formats()) {
      py::list contents;
      for (const auto& [bit, name] : {std::pair{io::state, "state"}, {io::equilibrium, "statics"},
                                      {io::time_series, "simulation"}, {io::ik_result, "ik"}, {io::mesh, "mesh"}})
        if (f.writes(bit)) contents.append(name);
      formats.append(py::dict(py::arg("extension") = std::string(f.extension),
                              py::arg("description") = std::string(f.description), py::arg("writes") = contents));
    }
    return formats;
  }, "The output formats result.write(path) picks from by extension: extension, description and "
     "what each writes (state, statics, simulation, ik, mesh).");

  // ---- scene data ----------------------------------------------------------------------------
  // Parameters by name from the model's declared list (softmanip.material_parameters(model)).
  auto material_get = [](const Material& mat, const std::string& name) {
    if (mat.index(name) < 0)
      throw py::key_error("material '" + mat.model + "' has no parameter '" + name + "'");
    return mat.value(name);
  };
  auto material_set = [](Material& mat, const std::string& name, double v) {
    if (mat.index(name) < 0)
      throw py::key_error("material '" + mat.model + "' has no parameter '" + name + "'");
    mat.set(name, v);
  };
  auto material_attr = [material_get](const char* name) {
    return [material_get, name](const Material& mat) {
      if (mat.index(name) < 0)
        throw py::attribute_error("material '" + mat.model + "' has no parameter '" + name + "'");
      return material_get(mat, name);
    };
  };
  auto material_set_attr = [material_set](const char* name) {
    return [material_set, name](Material& mat, double v) {
      if (mat.index(name) < 0)
        throw py::attribute_error("material '" + mat.model + "' has no parameter '" + name + "'");
      material_set(mat, name, v);
    };
  };
  py::class_<Material>(m, "Material",
                       "The elastic material: a registered model and its parameters (edited in place). "
                       "material['c10'] reads or writes a parameter by name; .parameters lists the names.")
      .def(py::init([](py::object mu, py::object kappa, const std::string& model, py::object values,
                       const py::kwargs& params) {
             if (!find_material_model(model))
               throw py::value_error("unknown material model '" + model + "'; expected one of: " +
                                     material_model_names());
             Material mat = Material::defaults(model);
             if (!values.is_none()) {
               const auto v = values.cast<std::vector<double>>();
               if (v.size() != mat.values.size())
                 throw py::value_error("material '" + model + "' has " + std::to_string(mat.values.size()) +
                                       " parameters, got " + std::to_string(v.size()) + " values");
               mat.values = v;
             }
             std::vector<std::pair<std::string, py::handle>> given;
             if (!mu.is_none()) given.emplace_back("mu", mu);
             if (!kappa.is_none()) given.emplace_back("kappa", kappa);
             for (const auto& [key, value] : params) given.emplace_back(key.cast<std::string>(), value);
             for (const auto& [name, value] : given) {
               if (mat.index(name) < 0)
                 throw py::type_error("material '" + model + "' has no parameter '" + name + "'");
               mat.set(name, value.cast<double>());
             }
             return mat;
           }),
           py::arg("mu") = py::none(), py::arg("kappa") = py::none(), py::arg("model") = "neo-hookean",
           py::arg("values") = py::none(),
           "Material(mu, kappa, model='neo-hookean', values=None, **parameters): the model's declared defaults, "
           "then values (in parameter order), then mu, kappa and the named parameters")
      .def_property("mu", material_attr("mu"), material_set_attr("mu"), "shear modulus [energy/area], > 0")
      .def_property("kappa", material_attr("kappa"), material_set_attr("kappa"),
                    "kappa: Lame's lambda at small strain (not the bulk modulus lambda + mu) [energy/area], > 0")
      .def_property(
          "model", [](const Material& mat) { return mat.model; },
          [](Material& mat, const std::string& model) {
            // A registered model keeps the parameters of the same name (mu, kappa), others take defaults.
            if (find_material_model(model)) mat = mat.with_model(model);
            else mat.model = model; // reported by validation, at /material/model
          },
          "registered model name (softmanip.material_models()); switching keeps parameters of the same name")
      .def_property(
          "values", [](const Material& mat) { return mat.values; },
          [](Material& mat, const std::vector<double>& v) { mat.values = v; },
          "the parameter values in the model's order (.parameters)")
      .def_property_readonly(
          "parameters",
          [](const Material& mat) {
            std::vector<std::string> names;
            if (const MaterialModelInfo* info = mat.info())
              for (const MaterialParameter& p : info->parameters) names.emplace_back(p.name);
            return names;
          },
          "the model's parameter names, in order")
      .def("__getitem__", material_get, py::arg("name"))
      .def("__setitem__", material_set, py::arg("name"), py::arg("value"))
      .def("__repr__", [](const Material& mat) {
        std::ostringstream s;
        s << "Material(";
        const MaterialModelInfo* info = mat.info();
        for (std::size_t i = 0; i < mat.values.size(); ++i)
          s << (info && i < info->parameters.size() ? info->parameters[i].name : "value" + std::to_string(i)) << "="
            << mat.values[i] << ", ";
        s << "model='" << mat.model << "')";
        return s.str();
      });

  py::class_<Handle>(m, "Handle",
                     "A rigid handle: pinned nodes whose anchors follow c + t + R(theta)(X - c); fixed handles "
                     "hold their nodes at rest and own no controls. center=None: the nodes' rest centroid "
                     "(filled in when the handle is put into a Scene's list and a Simulator is made).")
      .def(py::init(&make_handle), py::arg("nodes"), py::arg("center") = py::none(), py::arg("fixed") = false,
           py::arg("x_range") = py::none(), py::arg("y_range") = py::none(), py::arg("angle_range") = py::none())
      .def_readwrite("nodes", &Handle::nodes, "pinned node indices (a copy: assign a new list to change it)")
      .def_readwrite("center", &Handle::center, "rotation center c in rest space")
      .def_readwrite("fixed", &Handle::fixed)
      .def_property("x_range", [](const Handle& h) { return range_tuple(h.x_range); },
                    [](Handle& h, const py::object& r) { h.x_range = to_range(r); }, "(lower, upper) of t_x; None = unbounded")
      .def_property("y_range", [](const Handle& h) { return range_tuple(h.y_range); },
                    [](Handle& h, const py::object& r) { h.y_range = to_range(r); })
      .def_property("angle_range", [](const Handle& h) { return range_tuple(h.angle_range); },
                    [](Handle& h, const py::object& r) { h.angle_range = to_range(r); })
      .def("__repr__", [](const Handle& h) {
        return "Handle(" + std::to_string(h.nodes.size()) + " nodes" + (h.fixed ? ", fixed" : "") + ")";
      });

  py::class_<Feature>(m, "Feature", "A point carried by the body: s(x) = sum_k w_k x_{n_k}.")
      .def(py::init(&make_feature), py::arg("node") = py::none(), py::arg("nodes") = py::none(),
           py::arg("weights") = py::none())
      .def_readwrite("nodes", &Feature::nodes)
      .def_readwrite("weights", &Feature::weights)
      .def("__repr__", [](const Feature& f) {
        std::ostringstream s;
        s << "Feature(nodes=(" << f.nodes[0] << ", " << f.nodes[1] << ", " << f.nodes[2] << "), weights=("
          << f.weights[0] << ", " << f.weights[1] << ", " << f.weights[2] << "))";
        return s.str();
      });
  py::bind_vector<std::vector<Feature>>(m, "FeatureList");
  py::implicitly_convertible<py::list, std::vector<Feature>>();

  py::class_<Cable>(m, "Cable", "A cable through body points, optionally leaving towards a world point `pull`; "
                                "its tension (>= 0) is a control.")
      .def(py::init([](std::vector<Feature> points, const py::object& pull, const py::object& tension_range) {
             Cable c;
             c.points = std::move(points);
             c.has_pull = !pull.is_none();
             if (c.has_pull) c.pull = pull.cast<Eigen::Vector2d>();
             if (!tension_range.is_none()) c.tension_range = to_range(tension_range);
             return c;
           }),
           py::arg("points"), py::arg("pull") = py::none(), py::arg("tension_range") = py::none())
      .def_readwrite("points", &Cable::points)
      .def_property("pull", [](const Cable& c) -> py::object { return c.has_pull ? py::cast(c.pull) : py::none(); },
                    [](Cable& c, const py::object& p) {
                      c.has_pull = !p.is_none();
                      if (c.has_pull) c.pull = p.cast<Eigen::Vector2d>();
                    })
      .def_property("tension_range", [](const Cable& c) { return range_tuple(c.tension_range); },
                    [](Cable& c, const py::object& r) { c.tension_range = to_range(r); })
      .def("__repr__", [](const Cable& c) { return "Cable(" + std::to_string(c.points.size()) + " points)"; });

  py::class_<Cavity>(m, "Cavity", "A pressure cavity: a closed loop of nodes; its pressure is a control.")
      .def(py::init([](std::vector<int> nodes, const py::object& pressure_range) {
             Cavity c;
             c.nodes = std::move(nodes);
             c.pressure_range = to_range(pressure_range);
             return c;
           }),
           py::arg("nodes"), py::arg("pressure_range") = py::none())
      .def_readwrite("nodes", &Cavity::nodes)
      .def_property("pressure_range", [](const Cavity& c) { return range_tuple(c.pressure_range); },
                    [](Cavity& c, const py::object& r) { c.pressure_range = to_range(r); })
      .def("__repr__", [](const Cavity& c) { return "Cavity(" + std::to_string(c.nodes.size()) + " nodes)"; });

  py::class_<Load>(m, "Load", "A constant force on one node.")
      .def(py::init([](int node, Eigen::Vector2d force) { return Load{node, force}; }), py::arg("node"),
           py::arg("force"))
      .def_readwrite("node", &Load::node)
      .def_readwrite("force", &Load::force);

  py::bind_vector<std::vector<Handle>>(m, "HandleList");
  py::implicitly_convertible<py::list, std::vector<Handle>>();
  bind_kind_list<Cable>(m, "CableList");
  bind_kind_list<Cavity>(m, "CavityList");

  py::class_<ActuatorSpec>(m, "Actuator",
                           "One energy actuator of a scene, of any registered kind (softmanip.actuator_kinds()): "
                           "made from its scene-format entry by Scene.add_actuator, read back with to_dict().")
      .def_property_readonly("kind", [](const ActuatorSpec& a) { return std::string(a.kind()->name); },
                             "the kind's name ('cable', 'cavity', ...)")
      .def("to_json", [](const ActuatorSpec& a) { return a.kind()->write(a).dump(); },
           "its entry in the scene format (explicit nodes and weights), as JSON text")
      .def("to_dict", [](const ActuatorSpec& a) {
             return py::module_::import("json").attr("loads")(a.kind()->write(a).dump());
           }, "its entry in the scene format, as a dict")
      .def("__repr__", [](const ActuatorSpec& a) { return "Actuator(" + std::string(a.kind()->name) + ")"; });

  m.def("actuator_kinds", [] {
    py::list kinds;
    for (const ActuatorKind* k : actuator_kinds()) {
      py::list measures;
      for (const ActuatorMeasure& mm : k->measures) measures.append(py::make_tuple(mm.name, mm.unit));
      kinds.append(py::dict(py::arg("name") = k->name, py::arg("json_key") = k->json_key,
                            py::arg("description") = k->description, py::arg("control_word") = k->control_word,
                            py::arg("label") = k->style.label, py::arg("closed") = k->style.closed,
                            py::arg("color") = py::make_tuple(k->style.color[0], k->style.color[1], k->style.color[2]),
                            py::arg("measures") = measures));
    }
    return kinds;
  }, "The registered actuator kinds in the order of u: [{'name', 'json_key', 'description', 'control_word', "
     "'label', 'closed', 'color', 'measures'}]; label, closed and color are the pictures' draw style.");
  py::bind_vector<std::vector<Load>>(m, "LoadList");
  py::implicitly_convertible<py::list, std::vector<Load>>();

  py::class_<Scene>(m, "Scene", "A problem: mesh, material, handles, actuators, loads, features and targets.")
      .def(py::init([] { return default_scene(); }), "The default scene (the course's 1 x 0.1 bar).")
      .def_static("default", &default_scene, "The built-in default scene.")
      .def_static("load", &load_scene_py, py::arg("path"),
                  "Loads a scene file (or 'default'); ValueError with the JSON path on bad input.")
      .def_static("from_json",
                  [](const std::string& text, const std::string& base_dir) { return parse_scene(text, base_dir); },
                  py::arg("text"), py::arg("base_dir") = "",
                  "Parses scene JSON text (docs/scene-format.md); a mesh 'file' is relative to base_dir "
                  "(default: the working directory).")
      .def_readonly("warnings", &Scene::warnings,
                    "notes from reading the scene that are not errors (ignored mesh elements, reoriented "
                    "triangles), as a list of str")
      .def("to_json", [](const Scene& s) {
             Scene c(s);
             complete_handles(c);
             return scene_to_json(c);
           }, "The scene as JSON text that from_json reads back into an equal scene.")
      .def(py::pickle(
          // Through the scene's JSON (scene_to_json): explicit vertices and triangles, so the copy
          // needs no file (a worker on another machine reads it back as it is).
          [](const Scene& s) {
            Scene c(s);
            complete_handles(c);
            return py::make_tuple(scene_to_json(c));
          },
          [](const py::tuple& state) {
            if (state.size() != 1) throw py::value_error("Scene: unexpected pickled state");
            return parse_scene(state[0].cast<std::string>());
          }))
      .def("copy", [](const Scene& s) { return Scene(s); })
      .def("__copy__", [](const Scene& s) { return Scene(s); })
      .def("__deepcopy__", [](const Scene& s, py::dict) { return Scene(s); })
      .def("validate", [](Scene& s) { complete_handles(s); validate_scene(s); },
           "Checks the scene; raises ValueError naming the JSON path of the first problem.")
      .def_readwrite("material", &Scene::material, "the Material (edit its fields in place)")
      .def_property(
          "material_regions",
          [](const Scene& s) {
            py::list out;
            for (const MaterialRegion& r : s.regions) out.append(py::make_tuple(r.material, r.triangles));
            return out;
          },
          [](Scene& s, const std::vector<std::pair<Material, std::vector<int>>>& regions) {
            s.regions.clear();
            for (const auto& [material, triangles] : regions) s.regions.push_back({material, triangles});
          },
          "the \"materials\" regions as a list of (Material, triangle indices) pairs, later ones overriding "
          "earlier ones (a copy: assign a new list to change them)")
      .def_readwrite("density", &Scene::density)
      .def_readwrite("gravity", &Scene::gravity, "g as a read-only (2,) view; assign a new pair to change it")
      .def_readwrite("pin_stiffness", &Scene::pin_stiffness)
      .def_property("pin_mode", [](const Scene& s) { return std::string(to_string(s.pin_mode)); },
                    [](Scene& s, const std::string& v) {
                      if (!from_string(v, s.pin_mode)) throw py::value_error("pin_mode: expected 'penalty' or 'exact'");
                    })
      .def_readwrite("timestep", &Scene::timestep)
      .def_readwrite("handles", &Scene::handles, "list-like of Handle, edited in place")
      .def_property("cables", [](Scene& s) { return KindList<Cable>{&s}; },
                    [](Scene& s, const std::vector<Cable>& c) { KindList<Cable>{&s}.assign(c); },
                    py::keep_alive<0, 1>(), "list-like of Cable (the scene's cable actuators), edited in place")
      .def_property("cavities", [](Scene& s) { return KindList<Cavity>{&s}; },
                    [](Scene& s, const std::vector<Cavity>& c) { KindList<Cavity>{&s}.assign(c); },
                    py::keep_alive<0, 1>(), "list-like of Cavity (the scene's cavities), edited in place")
      .def_property("actuators", [](const Scene& s) { return s.actuators; },
                    [](Scene& s, const std::vector<ActuatorSpec>& a) { s.actuators = a; },
                    "every energy actuator, of any kind (a list of copies: assign to change, or add_actuator)")
      .def("add_actuator", [](Scene& s, const std::string& kind_name, const py::object& entry) {
             const ActuatorKind& kind = kind_named(kind_name);
             size_t index = 0;
             for (const ActuatorSpec& a : s.actuators) index += a.kind() == &kind;
             s.actuators.push_back(
                 kind.parse(json_of(entry), "/" + std::string(kind.json_key) + "/" + std::to_string(index), s));
             return s.actuators.back();
           }, py::arg("kind"), py::arg("entry"),
           "Appends an actuator of `kind` ('cable', 'cavity', 'force', ...) from its scene-format entry (a dict or "
           "JSON text), read against this scene's mesh; ValueError naming the JSON path on bad input.")
      .def_readwrite("loads", &Scene::loads, "list-like of Load, edited in place")
      .def_readwrite("features", &Scene::features, "list-like of Feature, edited in place")
      .def_property("targets", [](const Scene& s) { return points_array(s.targets); },
                    [](Scene& s, const py::object& t) { s.targets = to_points(t, "targets"); },
                    "(F, 2) array, one target per feature (a copy: assign to change)")
      .def_property("control", [](const Scene& s) { return Eigen::VectorXd(s.control); },
                    [](Scene& s, const py::object& u) { s.control = to_vector(u, "control"); },
                    "the initial controls u (a copy: assign to change)")
      .def_property_readonly("num_nodes", [](const Scene& s) { return s.mesh.num_nodes(); })
      .def_property_readonly("num_controls", [](Scene& s) {
        complete_handles(s);
        return make_control_layout(s).size();
      })
      .def_property_readonly("rest_positions", [](const Scene& s) { return rest_positions(s.mesh); },
                             "(N, 2) rest positions (a copy)")
      .def_property_readonly("triangles", [](const Scene& s) { return triangle_array(s.mesh.triangles); },
                             "(T, 3) node indices (a copy)")
      .def_property_readonly("control_names", [](Scene& s) {
        complete_handles(s);
        const ControlLayout layout = make_control_layout(s);
        std::vector<std::string> names;
        for (const ControlSpec& c : layout.specs) names.push_back(c.name);
        return names;
      })
      .def("__repr__", [](const Scene& s) {
        return "Scene(" + std::to_string(s.mesh.num_nodes()) + " nodes, " + std::to_string(s.mesh.num_triangles()) +
               " triangles, " + std::to_string(s.handles.size()) + " handles, " +
               std::to_string(s.actuators_of<Cable>().size()) + " cables, " +
               std::to_string(s.actuators_of<Cavity>().size()) + " cavities, " + std::to_string(s.features.size()) +
               " features)";
      });

  // ---- results and the simulator -------------------------------------------------------------
  py::class_<StaticsResult>(m, "StaticsResult", "The static equilibrium x*(u) of Simulator.statics.")
      .def_readonly("positions", &StaticsResult::positions,
                    "(N, 2) float64 equilibrium positions: a view of memory the result owns (no copy)")
      .def_readonly("control", &StaticsResult::control, "the controls u (1-D)")
      .def_readonly("converged", &StaticsResult::converged)
      .def_readonly("iterations", &StaticsResult::iterations, "Newton iterations (0 if the warm start was converged)")
      .def_readonly("energy", &StaticsResult::energy, "E(x*; u)")
      .def_readonly("gradient_norm", &StaticsResult::gradient_norm, "|grad E| at x*")
      .def_readonly("force_scale", &StaticsResult::force_scale, "the scale the tolerance is relative to")
      .def_readonly("factorizations", &StaticsResult::factorizations)
      .def_readonly("load_steps", &StaticsResult::load_steps,
                    "automatic load steps taken when one solve stalled far from equilibrium (the message says "
                    "so), else 1")
      .def_readonly("message", &StaticsResult::message)
      .def_readonly("simulator", &StaticsResult::simulator, "the Simulator that solved it")
      .def("write", [](const StaticsResult& r, const py::object& path) {
             const std::string p = py::str(path);
             write_statics(r, p);
             return p;
           }, py::arg("path"),
           "Writes the equilibrium to `path`, the format by its extension (softmanip.output_formats()): "
           ".json (positions, control, the solve's summary, the scene), .vtu (the state with every cell "
           "field) or a picture (.png, .svg, .pdf). Atomic: a failure leaves nothing. Raises OSError "
           "naming the path when it cannot be written, ValueError for an unsupported extension.")
      .def(py::pickle(
          [](const StaticsResult& r) {
            return py::make_tuple(r.positions, r.control, r.converged, r.iterations, r.energy, r.gradient_norm,
                                  r.force_scale, r.factorizations, r.message, r.simulator);
          },
          [](const py::tuple& t) {
            if (t.size() != 10) throw py::value_error("StaticsResult: unexpected pickled state");
            StaticsResult r;
            r.positions = t[0].cast<py::array_t<double>>();
            r.control = t[1].cast<py::array_t<double>>();
            r.converged = t[2].cast<bool>();
            r.iterations = t[3].cast<int>();
            r.energy = t[4].cast<double>();
            r.gradient_norm = t[5].cast<double>();
            r.force_scale = t[6].cast<double>();
            r.factorizations = t[7].cast<int>();
            r.message = t[8].cast<std::string>();
            r.simulator = t[9];
            return r;
          }))
      .def("__repr__", [](const StaticsResult& r) {
        std::ostringstream s;
        s << "StaticsResult(converged=" << (r.converged ? "True" : "False") << ", iterations=" << r.iterations
          << ", energy=" << r.energy << ", gradient_norm=" << r.gradient_norm << ")";
        return s.str();
      });

  py::class_<Simulator>(m, "Simulator")
      .def(py::init([](Scene scene) {
             complete_handles(scene);
             return std::make_unique<Simulator>(scene);
           }),
           py::arg("scene"))
      .def("statics", &statics, py::arg("u") = py::none(), py::kw_only(), py::arg("x0") = py::none(),
           py::arg("warm_start") = true,
           "Static equilibrium x*(u) = argmin_x E(x; u) by Newton, warm-started from the last equilibrium.")
      .def("_simulate", &simulate, py::arg("controls"), py::arg("timestep"), py::arg("x0") = py::none(),
           py::arg("v0") = py::none())
      .def("_objective_gradient", &objective_gradient, py::arg("u"), py::arg("targets"), py::arg("path"),
           py::arg("regularize"), py::arg("regularizer"), py::arg("fd_step"))
      .def("_objective", &objective, py::arg("u"), py::arg("targets"), py::arg("regularize"), py::arg("regularizer"))
      .def("_dxdu", &dxdu, py::arg("u"))
      .def("_energy", &energy_value, py::arg("x"), py::arg("u"), py::arg("terms"))
      .def("_gradient", &energy_gradient, py::arg("x"), py::arg("u"), py::arg("terms"))
      .def("_hessian", &energy_hessian, py::arg("x"), py::arg("u"), py::arg("project_psd"), py::arg("terms"))
      .def("_check_derivatives", &derivative_checks, py::arg("x"), py::arg("u"), py::arg("step"), py::arg("tolerance"),
           py::arg("max_dofs"), py::arg("terms"))
      .def("_ik", &ik, py::arg("targets"), py::arg("method"), py::arg("gradient"), py::arg("regularize"),
           py::arg("regularizer"), py::arg("max_iterations"), py::arg("tolerance"), py::arg("u0"), py::arg("x0"),
           py::arg("continuation"))
      .def("_render", &render, py::arg("positions"), py::arg("u"), py::arg("path"), py::arg("title"), py::arg("width"),
           py::arg("height"))
      .def("_time_statics", &time_statics, py::arg("u"), py::arg("repeats"))
      .def("_write_series", &write_series, py::arg("path"), py::arg("times"), py::arg("frames"), py::arg("controls"),
           py::arg("timestep"))
      .def("_write_ik", &write_ik, py::arg("path"), py::arg("result"))
      .def("reset", [](Simulator& s) {
             py::gil_scoped_release nogil;
             std::lock_guard<std::mutex> lock(s.mutex);
             s.x_last = s.model.rest;
           }, "Forgets the warm start: the next solve starts from the rest positions.")
      .def_readwrite("warm_start", &Simulator::warm_start,
                     "whether solves start from the last equilibrium (True) or from rest (False)")
      .def_property("newton_tolerance", [](const Simulator& s) { return s.newton.tolerance; },
                    [](Simulator& s, double v) {
                      check_positive_finite("newton_tolerance", v);
                      s.newton.tolerance = v;
                    }, "relative tolerance of Newton's ‖∇E‖ test (default 1e-9)")
      .def_property("newton_max_iterations", [](const Simulator& s) { return s.newton.max_iterations; },
                    [](Simulator& s, int v) {
                      check_positive_count("newton_max_iterations", v);
                      s.newton.max_iterations = v;
                    }, "Newton iterations per solve (default 100)")
      .def_property("newton_polish_iterations", [](const Simulator& s) { return s.newton.polish_iterations; },
                    [](Simulator& s, int v) {
                      if (v < 0) throw py::value_error("newton_polish_iterations must be >= 0");
                      s.newton.polish_iterations = v;
                    }, "extra Newton steps after convergence, each kept only if it lowers |grad E| (default 0; "
                       "raise it for finite differences of x*(u))")
      .def_property_readonly("scene", [](const Simulator& s) { return Scene(s.scene); },
                             "a copy of the scene the simulator was built from")
      .def_property_readonly("num_nodes", [](const Simulator& s) { return s.model.num_nodes; })
      .def_property_readonly("num_controls", [](const Simulator& s) { return s.model.num_controls(); })
      .def_property_readonly("rest_positions", [](const Simulator& s) { return rest_positions(s.scene.mesh); })
      .def_property_readonly("triangles", [](const Simulator& s) { return triangle_array(s.model.triangles); })
      .def_property_readonly("last_positions", [](const Simulator& s) { return positions_array(Eigen::VectorXd(s.x_last)); },
                             "the warm start (a copy)")
      .def("_set_last_positions", [](Simulator& s, const py::object& x_obj) {
             Eigen::VectorXd x = to_configuration(x_obj, s.n(), "last_positions");
             py::gil_scoped_release nogil;
             std::lock_guard<std::mutex> lock(s.mutex);
             s.x_last = std::move(x);
           }, py::arg("x"), "Sets the warm start (unpickling).")
      .def("_check_timestep", [](const Simulator& s, double h) { check_timestep(s.scene, h, "timestep"); },
           py::arg("timestep"), "Checks a time step as the CLI's --timestep (positive, finite, h² a double).")
      .def("_check_keyframes", [](const Simulator& s, const py::object& times_obj, const py::object& U_obj) {
             const Eigen::VectorXd times = to_vector(times_obj, "times");
             auto U = real_array(U_obj, "u");
             if (U.ndim() != 2) throw py::value_error("u: keyframes must be a 2-D array (K, m)");
             if (U.shape(0) != times.size())
               throw InputError("times", "expected " + std::to_string(U.shape(0)) + " keyframe times (one per row of u), got " +
                                             std::to_string(times.size()));
             std::vector<ControlKeyframe> keyframes(static_cast<std::size_t>(U.shape(0)));
             for (py::ssize_t k = 0; k < U.shape(0); ++k) {
               keyframes[static_cast<std::size_t>(k)].time = times[k];
               keyframes[static_cast<std::size_t>(k)].control =
                   Eigen::Map<const Eigen::VectorXd>(U.data(k, 0), U.shape(1));
             }
             check_keyframes(s.scene, keyframes, "times", "u");
           }, py::arg("times"), py::arg("controls"),
           "Checks keyframes as the CLI's --keyframes file: times finite and strictly increasing, "
           "controls of the scene's length, finite, within their bounds.")
      .def_property_readonly("control_names", [](const Simulator& s) {
        std::vector<std::string> names;
        for (const ControlSpec& c : s.model.controls.specs) names.push_back(c.name);
        return names;
      })
      .def_property_readonly("lower_bounds", [](const Simulator& s) { return Eigen::VectorXd(s.model.controls.lower); })
      .def_property_readonly("upper_bounds", [](const Simulator& s) { return Eigen::VectorXd(s.model.controls.upper); })
      .def("energy_densities", [](Simulator& s, const py::object& x) {
             return vector_array(energy_densities(s.model, to_configuration(x, s.n(), "x")));
           }, py::arg("x"), "Psi(F_t) per triangle at x (+inf for inverted triangles)")
      .def("cell_fields", [](Simulator& s, const py::object& x) {
             CellFields f = cell_fields(s.model, to_configuration(x, s.n(), "x"));
             const py::ssize_t T = f.size();
             Eigen::VectorXd sigma(9 * T); // row-major (T, 3, 3)
             for (py::ssize_t t = 0; t < T; ++t)
               for (int i = 0; i < 3; ++i)
                 for (int k = 0; k < 3; ++k) sigma[9 * t + 3 * i + k] = f.cauchy_stress[static_cast<std::size_t>(t)](i, k);
             py::dict out;
             out["energy_density"] = vector_array(std::move(f.energy_density));
             out["J"] = vector_array(std::move(f.J));
             out["cauchy_stress"] = adopt(std::move(sigma), {T, 3, 3});
             out["von_mises"] = vector_array(std::move(f.von_mises));
             return out;
           }, py::arg("x"),
           "{'energy_density', 'J', 'cauchy_stress' (T, 3, 3; plane strain), 'von_mises'} per triangle at x "
           "(docs/model.md section 13; NaN stresses and +inf energy density for inverted triangles)")
      .def("actuator_polylines", [](Simulator& s, const py::object& x_obj) {
             const Eigen::VectorXd x = to_configuration(x_obj, s.n(), "x");
             py::list out;
             for (const auto& a : s.model.actuators)
               out.append(py::make_tuple(a->kind(), points_array(a->polyline(x)), a->closed()));
             return out;
           }, py::arg("x"), "[(kind, (K, 2) points, closed)] per energy actuator (model order)")
      .def_property_readonly("actuator_controls", [](const Simulator& s) { return s.model.controls.actuators; },
                             "per energy actuator (model order): the indices of its controls in u")
      .def("pin_anchors", [](Simulator& s, const py::object& u) {
             Eigen::VectorXd p = pin_anchors(s.model, s.control(u));
             return positions_array(std::move(p));
           }, py::arg("u") = py::none(), "(P, 2) anchor positions of the pins at u")
      .def_property_readonly("pins", [](const Simulator& s) {
        py::list out;
        for (const Pin& p : s.model.pins) out.append(py::make_tuple(p.node, p.handle));
        return out;
      }, "[(node, handle)] per pin");

  m.def("set_blas_threads", [](const py::object& threads) {
          // Any int (10**20 too) is checked by the library's rule, as the CLI's --threads.
          if (!py::isinstance<py::int_>(threads) || py::isinstance<py::bool_>(threads))
            throw py::type_error("threads: expected an int, got " +
                                 py::str(py::type::of(threads).attr("__name__")).cast<std::string>());
          int overflow = 0;
          const long long n = PyLong_AsLongLongAndOverflow(threads.ptr(), &overflow);
          if (overflow != 0)
            throw ArgumentError("threads", "must be between 1 and " + std::to_string(kMaxThreads) + ", got " +
                                               py::str(threads).cast<std::string>());
          check_thread_count("threads", n);
          return set_blas_threads(static_cast<int>(n));
        }, py::arg("threads"),
        "Sets OpenBLAS's thread count for the whole process (CHOLMOD's supernodal factorizations call it). "
        "Returns False with another BLAS. The module never calls it on its own.");
  m.def("blas_threads", &blas_threads, "The count the last set_blas_threads applied (0: never called).");
  m.def("material_models", [] {
    std::vector<std::string> names;
    for (const auto& info : material_models()) names.push_back(info.name);
    return names;
  });
  m.def(
      "material_parameters",
      [](const std::string& model) {
        const MaterialModelInfo* info = find_material_model(model);
        if (!info)
          throw py::value_error("unknown material model '" + model + "'; expected one of: " + material_model_names());
        py::list out;
        for (const MaterialParameter& p : info->parameters) {
          py::dict d;
          d["name"] = p.name;
          d["unit"] = p.unit;
          d["bounds"] = p.bounds_text();
          d["default"] = p.default_value;
          d["description"] = p.description;
          out.append(d);
        }
        return out;
      },
      py::arg("model"), "The declared parameters of a material model: name, unit, bounds, default, description.");
  m.attr("default_regularizer_weight") = kDefaultRegularizerWeight;
  m.def("render_style", [] {
    const RenderStyle style = render_style();
    py::dict colors;
    for (const auto& [name, c] : style.colors) colors[py::str(name)] = py::make_tuple(c[0], c[1], c[2]);
    return py::dict(py::arg("colors") = colors, py::arg("cavity_fill_alpha") = style.cavity_fill_alpha,
                    py::arg("cable_label_offset") = style.cable_label_offset, py::arg("label_shade") = style.label_shade);
  }, "The Cairo pictures' styles (softmanip/render/render.hpp, RenderStyle): {'colors': {name: (r, g, b)}, "
     "'cavity_fill_alpha', 'cable_label_offset' (points above a cable's middle), 'label_shade'}");
}
