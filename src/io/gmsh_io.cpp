// Gmsh meshes in and out (include/softmanip/io/mesh_io.hpp): reading MSH files with softmanip's own
// reader (io/msh_reader.cpp; libgmsh never reads a file), meshing outlines through the Gmsh C API
// (loaded at first use), and writing MSH 4.1 ASCII text by hand (no Gmsh state needed).

#include "softmanip/io/mesh_io.hpp"
#include "io/msh_reader.hpp"
#include "softmanip/solve/linear_solver.hpp" // OutOfMemoryError
#include "softmanip/core/scene.hpp"

#include <gmshc.h> // declarations only: libgmsh is loaded at first use (see gm::api)

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <dlfcn.h>
#include <sys/resource.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace softmanip {

namespace {

// ---------------------------------------------------------------------------------------------
// The Gmsh C API, loaded at first use. Linking libgmsh would cost every process that links
// softmanip ~0.1 s at start-up (its and OpenCASCADE's static initialization), whether or not it
// ever reads a mesh; so the library is opened with dlopen when a mesh needs it, and stays loaded.
// `gm` mirrors the few C++ API calls used below, each throwing std::runtime_error with Gmsh's
// last error message when the C call reports one.

namespace gm {

struct Api {
  void* library = nullptr; ///< the dlopen handle of libgmsh
  decltype(&gmshInitialize) initialize = nullptr;
  decltype(&gmshFinalize) finalize = nullptr;
  decltype(&gmshOptionSetNumber) option_set_number = nullptr;
  decltype(&gmshModelAdd) model_add = nullptr;
  decltype(&gmshModelGetEntities) get_entities = nullptr;
  decltype(&gmshModelGetPhysicalGroups) get_physical_groups = nullptr;
  decltype(&gmshModelGetPhysicalName) get_physical_name = nullptr;
  decltype(&gmshModelGetEntitiesForPhysicalGroup) get_entities_for_physical_group = nullptr;
  decltype(&gmshModelAddPhysicalGroup) add_physical_group = nullptr;
  decltype(&gmshModelSetPhysicalName) set_physical_name = nullptr;
  decltype(&gmshModelMeshGetNodes) get_nodes = nullptr;
  decltype(&gmshModelMeshGetElements) get_elements = nullptr;
  decltype(&gmshModelMeshGenerate) generate = nullptr;
  decltype(&gmshModelGeoAddPoint) geo_add_point = nullptr;
  decltype(&gmshModelGeoAddLine) geo_add_line = nullptr;
  decltype(&gmshModelGeoAddCurveLoop) geo_add_curve_loop = nullptr;
  decltype(&gmshModelGeoAddPlaneSurface) geo_add_plane_surface = nullptr;
  decltype(&gmshModelGeoSynchronize) geo_synchronize = nullptr;
  decltype(&gmshLoggerGetLastError) get_last_error = nullptr;
  decltype(&gmshFree) free = nullptr;
};

/// The loaded API; throws std::runtime_error when libgmsh cannot be loaded. Called under the lock.
/// A dlopen failure for lack of memory: mapping a library's segments failed (mmap's ENOMEM under an
/// address-space limit; glibc's dlerror does not carry the errno), or an allocation did. Not
/// "cannot allocate memory in static TLS block", which is about TLS space, not memory.
bool out_of_memory_error(const std::string& e) {
  return e.find("failed to map segment") != std::string::npos ||
         (e.find("annot allocate memory") != std::string::npos && e.find("static TLS") == std::string::npos);
}

const Api& api() {
  static Api a;
  static std::string failure;
  static bool tried = false;
  if (!tried) {
    void* lib = nullptr;
    std::string errors;
    for (const char* name : {"libgmsh.so.4.8", "libgmsh.so"}) {
      // Local: the many symbols libgmsh carries must not capture those of libraries opened later.
      if ((lib = dlopen(name, RTLD_LAZY | RTLD_LOCAL))) break;
      const char* e = dlerror();
      errors += (errors.empty() ? "" : "; ") + std::string(e ? e : "?");
    }
    if (!lib && out_of_memory_error(errors)) {
      // Not remembered: with memory freed, a later call may load it.
      throw OutOfMemoryError("out of memory: Gmsh's library (libgmsh and its OpenCASCADE libraries, about 0.12 GB "
                             "of address space) cannot be loaded (" + errors +
                             "): the process has too little memory left (ulimit -v, or the machine's)",
                             120e6);
    }
    tried = true;
    if (!lib) {
      failure = "Gmsh is not available: libgmsh cannot be loaded (" + errors +
                "); install Debian's libgmsh4.8 (scripts/setup.sh)";
    } else {
      a.library = lib;
      const auto load = [&](auto& f, const char* name) {
        f = reinterpret_cast<std::remove_reference_t<decltype(f)>>(dlsym(lib, name));
        if (!f && failure.empty()) failure = std::string("Gmsh is not available: libgmsh lacks ") + name;
      };
      load(a.initialize, "gmshInitialize");
      load(a.finalize, "gmshFinalize");
      load(a.option_set_number, "gmshOptionSetNumber");
      load(a.model_add, "gmshModelAdd");
      load(a.get_entities, "gmshModelGetEntities");
      load(a.get_physical_groups, "gmshModelGetPhysicalGroups");
      load(a.get_physical_name, "gmshModelGetPhysicalName");
      load(a.get_entities_for_physical_group, "gmshModelGetEntitiesForPhysicalGroup");
      load(a.add_physical_group, "gmshModelAddPhysicalGroup");
      load(a.set_physical_name, "gmshModelSetPhysicalName");
      load(a.get_nodes, "gmshModelMeshGetNodes");
      load(a.get_elements, "gmshModelMeshGetElements");
      load(a.generate, "gmshModelMeshGenerate");
      load(a.geo_add_point, "gmshModelGeoAddPoint");
      load(a.geo_add_line, "gmshModelGeoAddLine");
      load(a.geo_add_curve_loop, "gmshModelGeoAddCurveLoop");
      load(a.geo_add_plane_surface, "gmshModelGeoAddPlaneSurface");
      load(a.geo_synchronize, "gmshModelGeoSynchronize");
      load(a.get_last_error, "gmshLoggerGetLastError");
      load(a.free, "gmshFree");
    }
  }
  if (!failure.empty()) throw std::runtime_error(failure);
  return a;
}

/// Throws Gmsh's last error when a call set ierr.
void check(int ierr) {
  if (ierr == 0) return;
  std::string message = "Gmsh failed";
  char* text = nullptr;
  int e = 0;
  api().get_last_error(&text, &e);
  if (text) {
    if (*text) message = text;
    api().free(text);
  }
  // Gmsh's C API turns its exceptions into an error code; an allocation failure stays one.
  if (message.find("bad_alloc") != std::string::npos || message.find("emory") != std::string::npos)
    throw OutOfMemoryError("out of memory: Gmsh failed (" + message + ")", 0.0);
  throw std::runtime_error(message);
}

/// Copies a Gmsh-allocated array into a vector and frees it.
template <class T> std::vector<T> take(T* data, std::size_t n) {
  std::vector<T> v(data, data + n);
  api().free(data);
  return v;
}

using vectorpair = std::vector<std::pair<int, int>>;

vectorpair take_pairs(int* data, std::size_t n) {
  const std::vector<int> flat = take(data, n);
  vectorpair out;
  for (std::size_t k = 0; k + 1 < flat.size(); k += 2) out.push_back({flat[k], flat[k + 1]});
  return out;
}

void initialize() {
  int e = 0;
  api().initialize(0, nullptr, /*readConfigFiles=*/0, &e);
  check(e);
}
void finalize() {
  int e = 0;
  api().finalize(&e);
}
namespace option {
void setNumber(const char* name, double value) {
  int e = 0;
  api().option_set_number(name, value, &e);
  check(e);
}
} // namespace option

namespace model {
void add(const char* name) {
  int e = 0;
  api().model_add(name, &e);
  check(e);
}
void getEntities(vectorpair& dim_tags) {
  int* p = nullptr;
  std::size_t n = 0;
  int e = 0;
  api().get_entities(&p, &n, -1, &e);
  check(e);
  dim_tags = take_pairs(p, n);
}
void getPhysicalGroups(vectorpair& dim_tags) {
  int* p = nullptr;
  std::size_t n = 0;
  int e = 0;
  api().get_physical_groups(&p, &n, -1, &e);
  check(e);
  dim_tags = take_pairs(p, n);
}
void getPhysicalName(int dim, int tag, std::string& name) {
  char* p = nullptr;
  int e = 0;
  api().get_physical_name(dim, tag, &p, &e);
  check(e);
  name = p ? p : "";
  if (p) api().free(p);
}
void getEntitiesForPhysicalGroup(int dim, int tag, std::vector<int>& tags) {
  int* p = nullptr;
  std::size_t n = 0;
  int e = 0;
  api().get_entities_for_physical_group(dim, tag, &p, &n, &e);
  check(e);
  tags = take(p, n);
}
int addPhysicalGroup(int dim, std::vector<int> tags, int tag) {
  int e = 0;
  const int t = api().add_physical_group(dim, tags.data(), tags.size(), tag, &e);
  check(e);
  return t;
}
void setPhysicalName(int dim, int tag, const std::string& name) {
  int e = 0;
  api().set_physical_name(dim, tag, name.c_str(), &e);
  check(e);
}

namespace mesh {
void getNodes(std::vector<std::size_t>& tags, std::vector<double>& coord) {
  std::size_t *t = nullptr, nt = 0, nc = 0, np = 0;
  double *c = nullptr, *param = nullptr;
  int e = 0;
  api().get_nodes(&t, &nt, &c, &nc, &param, &np, -1, -1, 0, 0, &e);
  check(e);
  tags = take(t, nt);
  coord = take(c, nc);
  if (param) api().free(param);
}
void getElements(std::vector<int>& types, std::vector<std::vector<std::size_t>>& element_tags,
                 std::vector<std::vector<std::size_t>>& node_tags, int dim, int tag) {
  int* ty = nullptr;
  std::size_t nty = 0, **et = nullptr, *et_n = nullptr, et_nn = 0, **nd = nullptr, *nd_n = nullptr, nd_nn = 0;
  int e = 0;
  api().get_elements(&ty, &nty, &et, &et_n, &et_nn, &nd, &nd_n, &nd_nn, dim, tag, &e);
  check(e);
  types = take(ty, nty);
  element_tags.clear();
  node_tags.clear();
  for (std::size_t k = 0; k < et_nn; ++k) element_tags.push_back(take(et[k], et_n[k]));
  for (std::size_t k = 0; k < nd_nn; ++k) node_tags.push_back(take(nd[k], nd_n[k]));
  api().free(et);
  api().free(et_n);
  api().free(nd);
  api().free(nd_n);
}
void generate(int dim) {
  int e = 0;
  api().generate(dim, &e);
  check(e);
}
} // namespace mesh

namespace geo {
int addPoint(double x, double y, double z, double size) {
  int e = 0;
  const int t = api().geo_add_point(x, y, z, size, -1, &e);
  check(e);
  return t;
}
int addLine(int a, int b) {
  int e = 0;
  const int t = api().geo_add_line(a, b, -1, &e);
  check(e);
  return t;
}
int addCurveLoop(std::vector<int> curves) {
  int e = 0;
  const int t = api().geo_add_curve_loop(curves.data(), curves.size(), -1, 0, &e);
  check(e);
  return t;
}
int addPlaneSurface(std::vector<int> loops) {
  int e = 0;
  const int t = api().geo_add_plane_surface(loops.data(), loops.size(), -1, &e);
  check(e);
  return t;
}
void synchronize() {
  int e = 0;
  api().geo_synchronize(&e);
  check(e);
}
} // namespace geo
} // namespace model
} // namespace gm

// ---------------------------------------------------------------------------------------------
// One Gmsh session at a time.

std::mutex& gmsh_mutex() {
  static std::mutex m; // Gmsh's state is global to the process: one user at a time
  return m;
}

/// The calling thread's OpenMP thread count, read and set through libgomp (which libgmsh links)
/// without making softmanip depend on OpenMP: Gmsh's initialization sets it to 1, and the caller's
/// own parallel regions must not change because a mesh was read.
struct OmpThreads {
  using Get = int (*)();
  using Set = void (*)(int);
  Get get = nullptr;
  Set set = nullptr;
  int saved = 0;
  /// Reads the count from the libgomp libgmsh uses (found through libgmsh's handle, which
  /// searches its dependencies; the process's libgomp when one was loaded before, same soname).
  void capture(void* library) {
    get = reinterpret_cast<Get>(dlsym(library, "omp_get_max_threads"));
    set = reinterpret_cast<Set>(dlsym(library, "omp_set_num_threads"));
    saved = get ? get() : 0;
  }
  void restore() const {
    if (get && set && saved > 0 && get() != saved) set(saved);
  }
};

/// A Gmsh API session under the lock: initialized without configuration files, silent, one
/// thread; finalized (and the OpenMP thread count restored) on destruction.
class GmshSession {
public:
  GmshSession() : lock_(gmsh_mutex()) {
    threads_.capture(gm::api().library); // gm::api() loads libgmsh (and the libgomp it links) on first use
    try {
      gm::initialize(); // without reading configuration files
      initialized_ = true;
      gm::option::setNumber("General.Terminal", 0);
      gm::option::setNumber("General.NumThreads", 1);
      gm::option::setNumber("Mesh.MaxNumThreads2D", 1);
    } catch (...) {
      // No destructor runs for a constructor that throws: undo here.
      if (initialized_) gm::finalize();
      threads_.restore();
      throw;
    }
  }
  ~GmshSession() {
    if (initialized_) gm::finalize();
    threads_.restore();
  }
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;

private:
  std::lock_guard<std::mutex> lock_;
  OmpThreads threads_; // captured before gm::initialize
  bool initialized_ = false;
};

/// Runs f, turning any other exception (gm's std::runtime_error with Gmsh's message, or anything
/// else) into InputError(where, prefix + message); InputError passes through.
template <class F> void gmsh_call(const std::string& where, const std::string& prefix, F&& f) {
  std::string message;
  try {
    f();
    return;
  } catch (const InputError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw; // out of memory (exit status 4), not a problem of the outline
  } catch (const std::exception& e) {
    message = e.what();
  } catch (const std::string& s) {
    message = s;
  } catch (const char* s) {
    message = s;
  } catch (...) {
    message = "unknown error";
  }
  throw InputError(where, prefix + (message.empty() ? "Gmsh failed" : message));
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

std::string short_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

// ---------------------------------------------------------------------------------------------
// The current Gmsh model as an ImportedMesh.

/// The current Gmsh model (a meshed outline) in Gmsh's numbering, for msh::import.
msh::Model gmsh_model() {
  msh::Model m;
  std::vector<std::size_t> tags;
  std::vector<double> coord;
  gm::model::mesh::getNodes(tags, coord);
  std::vector<std::size_t> order(tags.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return tags[a] < tags[b]; });
  for (const std::size_t k : order) {
    m.node_tags.push_back(tags[k]);
    m.coords.insert(m.coords.end(), &coord[3 * k], &coord[3 * k] + 3);
  }
  gm::vectorpair entities;
  gm::model::getEntities(entities);
  for (const auto& [dim, tag] : entities) {
    std::vector<int> types;
    std::vector<std::vector<std::size_t>> element_tags, element_nodes;
    gm::model::mesh::getElements(types, element_tags, element_nodes, dim, tag);
    for (std::size_t i = 0; i < types.size(); ++i) {
      const std::size_t per = static_cast<std::size_t>(msh::element_type_nodes(types[i]));
      for (std::size_t e = 0; e < element_tags[i].size(); ++e) {
        msh::Element el;
        el.tag = element_tags[i][e];
        el.type = types[i];
        el.dim = dim;
        el.entity = tag;
        el.first = m.element_nodes.size();
        if (per > 0) m.element_nodes.insert(m.element_nodes.end(), element_nodes[i].begin() + e * per,
                                            element_nodes[i].begin() + (e + 1) * per);
        m.elements.push_back(el);
      }
    }
  }
  gm::vectorpair groups;
  gm::model::getPhysicalGroups(groups);
  for (const auto& [dim, ptag] : groups) {
    gm::model::getPhysicalName(dim, ptag, m.names[{dim, ptag}]);
    std::vector<int> group_entities;
    gm::model::getEntitiesForPhysicalGroup(dim, ptag, group_entities);
    for (const int entity : group_entities) m.physicals[{dim, entity}].push_back(ptag);
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// Outline geometry checks.

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double signed_polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) a += cross(p[k], p[(k + 1) % p.size()]);
  return 0.5 * a;
}

int orientation(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const double v = cross(b - a, c - a);
  return (v > 0) - (v < 0);
}

bool on_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  return orientation(a, b, p) == 0 && p.x() >= std::min(a.x(), b.x()) && p.x() <= std::max(a.x(), b.x()) &&
         p.y() >= std::min(a.y(), b.y()) && p.y() <= std::max(a.y(), b.y());
}

/// Closed segments [a, b] and [c, d] share a point.
bool segments_meet(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                   const Eigen::Vector2d& d) {
  const int o1 = orientation(a, b, c), o2 = orientation(a, b, d), o3 = orientation(c, d, a), o4 = orientation(c, d, b);
  if (o1 != o2 && o3 != o4) return true; // the general case, touching included
  return on_segment(a, b, c) || on_segment(a, b, d) || on_segment(c, d, a) || on_segment(c, d, b);
}

bool inside_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    if ((poly[i].y() > p.y()) != (poly[j].y() > p.y()) &&
        p.x() < (poly[j].x() - poly[i].x()) * (p.y() - poly[i].y()) / (poly[j].y() - poly[i].y()) + poly[i].x())
      in = !in;
  return in;
}

std::string point_text(const Eigen::Vector2d& p) { return "(" + short_number(p.x()) + ", " + short_number(p.y()) + ")"; }

/// A polygon's vertices with a closing repeat of the first dropped; checks ≥ 3 vertices, finite,
/// no repeated consecutive vertex, simple, non-zero area.
std::vector<Eigen::Vector2d> checked_polygon(std::vector<Eigen::Vector2d> p, const std::string& path) {
  if (p.size() >= 2 && p.front() == p.back()) p.pop_back(); // a closed ring [a, b, c, a]
  if (p.size() < 3) throw InputError(path, "a polygon needs at least 3 vertices, got " + std::to_string(p.size()));
  for (std::size_t k = 0; k < p.size(); ++k)
    if (!p[k].allFinite()) throw InputError(path + "/" + std::to_string(k), "vertex is not finite");
  const std::size_t n = p.size();
  for (std::size_t k = 0; k < n; ++k)
    if (p[k] == p[(k + 1) % n])
      throw InputError(path + "/" + std::to_string((k + 1) % n),
                       "vertex " + point_text(p[k]) + " repeats the one before it (a zero-length edge)");
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector2d &a = p[i], &b = p[(i + 1) % n], &c = p[j], &d = p[(j + 1) % n];
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      bool bad;
      if (!adjacent) {
        bad = segments_meet(a, b, c, d);
      } else {
        // Adjacent edges share one vertex; they may not fold back over each other.
        const Eigen::Vector2d &shared = j == i + 1 ? b : a, &end1 = j == i + 1 ? a : b, &end2 = j == i + 1 ? d : c;
        bad = orientation(end1, shared, end2) == 0 && (end1 - shared).dot(end2 - shared) > 0;
      }
      if (bad)
        throw InputError(path, "the polygon intersects itself: edge " + std::to_string(i) + " " + point_text(a) +
                                   "-" + point_text(b) + " meets edge " + std::to_string(j) + " " + point_text(c) +
                                   "-" + point_text(d));
    }
  if (std::abs(signed_polygon_area(p)) <= 0) throw InputError(path, "the polygon has zero area");
  return p;
}

/// Refuses an outline feature Gmsh cannot resolve. Gmsh merges points closer than its geometric
/// tolerance, 10⁻⁸ of the model's size, and then throws inside its meshers, where nothing can catch
/// it (the process aborts: a 250 000 × 0.001 strip at size 1 did). Every polygon edge and the mesh
/// size must be at least kMinFeature (100× that tolerance) of the outline's bounding-box diagonal.
constexpr double kMinFeature = 1e-6;

void check_resolvable(const std::vector<Eigen::Vector2d>& poly, const std::string& path, double extent) {
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const double edge = (poly[(k + 1) % poly.size()] - poly[k]).norm();
    if (edge < kMinFeature * extent)
      throw InputError(path + "/" + std::to_string(k),
                       "the edge from vertex " + std::to_string(k) + " is " + short_number(edge) + " long, " +
                           short_number(edge / extent) + " of the outline's extent " + short_number(extent) +
                           "; Gmsh cannot resolve features below " + short_number(kMinFeature) +
                           " of the extent (rescale the outline or remove the edge)");
  }
}

double polygon_perimeter(const std::vector<Eigen::Vector2d>& p) {
  double length = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) length += (p[(k + 1) % p.size()] - p[k]).norm();
  return length;
}

/// Triangles of an outline of area A and boundary length P meshed at size h: 2A / (√3/4·h²), twice
/// the equilateral triangles of side h that tile the area, plus P/h, one per boundary edge (which
/// dominates for long thin shapes, whose area term alone stays small).
double outline_triangles(double area, double perimeter, double h) {
  return 2.0 * area / (std::sqrt(3.0) / 4.0 * h * h) + perimeter / h;
}

/// The size h at which outline_triangles(area, perimeter, h) = triangles: the positive root of
/// a·u² + P·u − T = 0 in u = 1/h (a = 2A/(√3/4)), written without cancellation.
double outline_size_for(double area, double perimeter, double triangles) {
  const double a = 2.0 * area / (std::sqrt(3.0) / 4.0);
  return (perimeter + std::sqrt(perimeter * perimeter + 4.0 * a * triangles)) / (2.0 * triangles);
}

/// Address space of Gmsh's libraries and its own state (libgmsh and OpenCASCADE map about 0.12 GB).
/// With the next constant, fitted to `softmanip mesh` runs under ulimit -v on a 2 × 1 rectangle:
/// 46 000 triangles (93 000 estimated) need 0.13–0.16 GB beyond the CLI's own address space,
/// 185 000 (371 000 estimated) 0.27–0.32 GB; the fit, 0.12 GB + 0.65 kB per estimated triangle,
/// gives 0.18 and 0.36 GB.
constexpr double kGmshBytes = 0.12e9;
/// Address space Gmsh's 2D meshing takes per estimated triangle (outline_triangles counts about
/// twice the triangles Gmsh makes): its mesh, the Delaunay kernel's structures, softmanip's copy.
constexpr double kMeshingBytesPerTriangle = 650.0;

struct MemoryLeft {
  double bytes = INFINITY;
  std::string what;
};

/// What the process may still allocate: the smaller of the address space left under its limit
/// (RLIMIT_AS, ulimit -v, less the mapped size from /proc/self/statm) and the machine's
/// MemAvailable. Only read, never set.
MemoryLeft memory_left() {
  MemoryLeft left;
  left.what = "no limit known";
  rlimit limit{};
  if (::getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    std::ifstream statm("/proc/self/statm");
    double pages = 0.0;
    if (statm >> pages) {
      left.bytes = static_cast<double>(limit.rlim_cur) - pages * static_cast<double>(::sysconf(_SC_PAGESIZE));
      left.what = "the address-space limit, ulimit -v";
    }
  }
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  double kb = 0.0;
  while (meminfo >> key >> kb) {
    if (key == "MemAvailable:") {
      if (kb * 1024.0 < left.bytes) left = {kb * 1024.0, "MemAvailable"};
      break;
    }
    meminfo.ignore(256, '\n');
  }
  left.bytes = std::max(left.bytes, 0.0);
  return left;
}

std::string gigabytes(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2g GB", bytes / 1e9);
  return text;
}

bool polygons_meet(const std::vector<Eigen::Vector2d>& p, const std::vector<Eigen::Vector2d>& q) {
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < q.size(); ++j)
      if (segments_meet(p[i], p[(i + 1) % p.size()], q[j], q[(j + 1) % q.size()])) return true;
  return false;
}

} // namespace

// ---------------------------------------------------------------------------------------------

ImportedMesh read_gmsh_data(std::string_view data, const std::string& name) {
  return msh::import(msh::parse(data, name), name);
}

ImportedMesh read_gmsh_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (status.type() == fs::file_type::not_found) throw InputError(path, "cannot read file: no such file");
  if (status.type() == fs::file_type::none) throw InputError(path, "cannot read file: " + ec.message());
  if (status.type() == fs::file_type::directory) throw InputError(path, "cannot read file: it is a directory");
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".msh") throw InputError(path, "not a Gmsh mesh file: expected the extension .msh, got \"" + ext + "\"");
  if (status.type() != fs::file_type::regular)
    throw InputError(path, "cannot read file: it is not a regular file (a device, FIFO or socket)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot read file: it cannot be opened");
  // The whole file in memory: the reader checks each count against the bytes that remain.
  std::string data;
  const auto size = fs::file_size(path, ec);
  if (!ec) data.reserve(static_cast<std::size_t>(size));
  data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, "cannot read file: a read error");
  return read_gmsh_data(data, path);
}

ImportedMesh mesh_outline(const Outline& input, const std::string& path) {
  const std::string opath = path + "/outline", hpath = path + "/holes", spath = path + "/size";
  constexpr std::size_t max_vertices = 20000; // the simplicity checks are quadratic
  std::size_t total = input.outline.size();
  for (const auto& h : input.holes) total += h.size();
  if (total > max_vertices)
    throw InputError(path, "too many polygon vertices (" + std::to_string(total) + " > " +
                               std::to_string(max_vertices) + ")");
  const std::vector<Eigen::Vector2d> outline = checked_polygon(input.outline, opath);
  std::vector<std::vector<Eigen::Vector2d>> holes;
  double area = std::abs(signed_polygon_area(outline));
  for (std::size_t k = 0; k < input.holes.size(); ++k) {
    const std::string p = hpath + "/" + std::to_string(k);
    holes.push_back(checked_polygon(input.holes[k], p));
    const auto& hole = holes.back();
    if (polygons_meet(hole, outline)) throw InputError(p, "the hole touches or crosses the outline");
    if (!inside_polygon(outline, hole[0]))
      throw InputError(p, "the hole lies outside the outline (its vertex " + point_text(hole[0]) + " is outside)");
    for (std::size_t m = 0; m < k; ++m)
      if (polygons_meet(hole, holes[m]) || inside_polygon(holes[m], hole[0]) || inside_polygon(hole, holes[m][0]))
        throw InputError(p, "the hole overlaps hole " + std::to_string(m));
    area -= std::abs(signed_polygon_area(hole));
  }
  double perimeter = polygon_perimeter(outline);
  for (const auto& hole : holes) perimeter += polygon_perimeter(hole);
  const double h = input.size;
  if (!(h > 0) || !std::isfinite(h)) throw InputError(spath, "must be positive, got " + short_number(h));
  const double estimate = outline_triangles(area, perimeter, h);
  if (!(estimate <= kMaxOutlineTriangles))
    throw InputError(spath, "size " + short_number(h) + " would give about " + short_number(estimate) +
                                " triangles (2·area/(√3/4·h²) + perimeter/h, area " + short_number(area) +
                                ", perimeter " + short_number(perimeter) + "); at most " +
                                short_number(kMaxOutlineTriangles) + " are allowed: choose a size of at least " +
                                short_number(outline_size_for(area, perimeter, kMaxOutlineTriangles)));
  // Gmsh meshes inside an OpenMP region, where a failed allocation cannot be caught (the process
  // aborts): a mesh that would not fit is refused here, before Gmsh starts.
  const double needed = kGmshBytes + kMeshingBytesPerTriangle * estimate;
  const MemoryLeft left = memory_left();
  if (needed > left.bytes)
    throw OutOfMemoryError(spath + ": meshing the outline at size " + short_number(h) + " gives about " +
                               short_number(estimate) + " triangles and needs about " + gigabytes(needed) +
                               " (Gmsh's libraries and " + short_number(kMeshingBytesPerTriangle / 1000) +
                               " kB per estimated triangle); " + gigabytes(left.bytes) + " are available (" + left.what +
                               ")" +
                               (left.bytes > kGmshBytes
                                    ? ": choose a size of at least " +
                                          short_number(outline_size_for(area, perimeter,
                                                                        (left.bytes - kGmshBytes) /
                                                                            kMeshingBytesPerTriangle))
                                    : ""),
                           needed);

  Eigen::Vector2d lo = outline[0], hi = outline[0];
  for (const auto& v : outline) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const double extent = (hi - lo).norm();
  check_resolvable(outline, opath, extent);
  for (std::size_t k = 0; k < holes.size(); ++k) check_resolvable(holes[k], hpath + "/" + std::to_string(k), extent);
  if (h < kMinFeature * extent)
    throw InputError(spath, "size " + short_number(h) + " is " + short_number(h / extent) + " of the outline's extent " +
                                short_number(extent) + "; Gmsh cannot resolve features below " +
                                short_number(kMinFeature) + " of the extent");

  ImportedMesh out;
  gmsh_call(path, "Gmsh could not mesh the outline: ", [&] {
    GmshSession session;
    gm::model::add("outline");
    // Fixed settings: the result must not depend on anyone's gmshrc or on thread timing.
    gm::option::setNumber("Mesh.Algorithm", 6); // Frontal-Delaunay
    gm::option::setNumber("Mesh.RandomSeed", 1);
    gm::option::setNumber("Mesh.ElementOrder", 1);
    gm::option::setNumber("Mesh.RecombineAll", 0);
    gm::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
    gm::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 1);
    gm::option::setNumber("Mesh.MeshSizeMax", h);
    const auto add_loop = [&](const std::vector<Eigen::Vector2d>& poly, std::vector<int>& lines) {
      std::vector<int> points;
      for (const auto& p : poly) points.push_back(gm::model::geo::addPoint(p.x(), p.y(), 0.0, h));
      for (std::size_t k = 0; k < points.size(); ++k)
        lines.push_back(gm::model::geo::addLine(points[k], points[(k + 1) % points.size()]));
      return gm::model::geo::addCurveLoop(lines);
    };
    std::vector<int> loops;
    std::vector<std::vector<int>> lines(holes.size() + 1);
    loops.push_back(add_loop(outline, lines[0]));
    for (std::size_t k = 0; k < holes.size(); ++k) loops.push_back(add_loop(holes[k], lines[k + 1]));
    gm::model::geo::addPlaneSurface(loops);
    gm::model::geo::synchronize();
    for (std::size_t k = 0; k < lines.size(); ++k) {
      const int tag = gm::model::addPhysicalGroup(1, lines[k], static_cast<int>(k) + 1);
      gm::model::setPhysicalName(1, tag, k == 0 ? "outline" : "hole" + std::to_string(k - 1));
    }
    gm::model::mesh::generate(2);
    out = msh::import(gmsh_model(), path);
  });
  return out;
}

std::string gmsh_text(const Mesh& mesh, const std::vector<MeshGroup>& groups) {
  // Physical tags: the group's own when positive and not yet taken in its dimension.
  std::vector<int> ptag(groups.size());
  for (int dim = 0; dim <= 2; ++dim) {
    std::set<int> taken;
    for (std::size_t g = 0; g < groups.size(); ++g)
      if (groups[g].dim == dim && groups[g].tag > 0 && taken.insert(groups[g].tag).second) ptag[g] = groups[g].tag;
    int next = taken.empty() ? 1 : *taken.rbegin() + 1;
    for (std::size_t g = 0; g < groups.size(); ++g)
      if (groups[g].dim == dim && ptag[g] == 0) ptag[g] = next++;
  }
  // Elements grouped into entities by the set of groups they belong to.
  using Signature = std::vector<int>; // physical tags
  std::map<Signature, std::vector<int>> surfaces;                   // -> triangle indices
  std::map<Signature, std::vector<std::array<int, 2>>> curves;      // -> edges
  std::map<int, Signature> points;                                  // node -> physical tags
  {
    std::vector<Signature> of_triangle(mesh.triangles.size());
    std::map<std::array<int, 2>, Signature> of_edge;
    std::vector<std::array<int, 2>> edge_order;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const MeshGroup& G = groups[g];
      if (G.dim == 2)
        for (int t : G.triangles) of_triangle[t].push_back(ptag[g]);
      if (G.dim == 1)
        for (const auto& e : G.edges) {
          auto [it, fresh] = of_edge.try_emplace(e);
          if (fresh) edge_order.push_back(e);
          it->second.push_back(ptag[g]);
        }
      if (G.dim == 0)
        for (int p : G.points) points[p].push_back(ptag[g]);
    }
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) surfaces[of_triangle[t]].push_back(static_cast<int>(t));
    for (const auto& e : edge_order) curves[of_edge[e]].push_back(e);
  }
  std::ostringstream out;
  out << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
  if (!groups.empty()) {
    out << "$PhysicalNames\n" << groups.size() << '\n';
    for (std::size_t g = 0; g < groups.size(); ++g) {
      std::string name = groups[g].name;
      std::replace(name.begin(), name.end(), '"', '\''); // MSH names are quoted, with no escapes
      out << groups[g].dim << ' ' << ptag[g] << " \"" << name << "\"\n";
    }
    out << "$EndPhysicalNames\n";
  }
  const auto box = [&](const std::vector<int>& nodes) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = Eigen::Vector2d::Constant(-INFINITY);
    for (int i : nodes) lo = lo.cwiseMin(node(mesh.rest, i)), hi = hi.cwiseMax(node(mesh.rest, i));
    return number(lo.x()) + ' ' + number(lo.y()) + " 0 " + number(hi.x()) + ' ' + number(hi.y()) + " 0";
  };
  const auto tags_text = [](const Signature& s) {
    std::string t = std::to_string(s.size());
    for (int p : s) t += ' ' + std::to_string(p);
    return t;
  };
  out << "$Entities\n" << points.size() << ' ' << curves.size() << ' ' << surfaces.size() << " 0\n";
  int tag = 0;
  for (const auto& [p, sig] : points)
    out << ++tag << ' ' << number(node(mesh.rest, p).x()) << ' ' << number(node(mesh.rest, p).y()) << " 0 "
        << tags_text(sig) << '\n';
  tag = 0;
  for (const auto& [sig, edges] : curves) {
    std::vector<int> nodes;
    for (const auto& e : edges) nodes.insert(nodes.end(), e.begin(), e.end());
    out << ++tag << ' ' << box(nodes) << ' ' << tags_text(sig) << " 0\n";
  }
  tag = 0;
  for (const auto& [sig, tris] : surfaces) {
    std::vector<int> nodes;
    for (int t : tris) nodes.insert(nodes.end(), mesh.triangles[t].begin(), mesh.triangles[t].end());
    out << ++tag << ' ' << box(nodes) << ' ' << tags_text(sig) << " 0\n";
  }
  out << "$EndEntities\n";
  // All nodes in one block on the first surface: elements of any entity may use them.
  const int n = mesh.num_nodes();
  out << "$Nodes\n1 " << n << " 1 " << n << "\n2 1 0 " << n << '\n';
  for (int i = 1; i <= n; ++i) out << i << '\n';
  for (int i = 0; i < n; ++i) out << number(node(mesh.rest, i).x()) << ' ' << number(node(mesh.rest, i).y()) << " 0\n";
  out << "$EndNodes\n";
  std::size_t num_elements = mesh.triangles.size() + points.size();
  for (const auto& [sig, edges] : curves) num_elements += edges.size();
  const std::size_t blocks = surfaces.size() + curves.size() + points.size();
  // Triangles first, in mesh order (tags 1…T), whichever surface block holds them.
  std::vector<std::size_t> triangle_tag(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) triangle_tag[t] = t + 1;
  out << "$Elements\n" << blocks << ' ' << num_elements << " 1 " << num_elements << '\n';
  tag = 0;
  for (const auto& [sig, tris] : surfaces) {
    out << "2 " << ++tag << " 2 " << tris.size() << '\n';
    for (int t : tris) {
      const auto& tri = mesh.triangles[t];
      out << triangle_tag[t] << ' ' << tri[0] + 1 << ' ' << tri[1] + 1 << ' ' << tri[2] + 1 << '\n';
    }
  }
  std::size_t next = mesh.triangles.size() + 1;
  tag = 0;
  for (const auto& [sig, edges] : curves) {
    out << "1 " << ++tag << " 1 " << edges.size() << '\n';
    for (const auto& e : edges) out << next++ << ' ' << e[0] + 1 << ' ' << e[1] + 1 << '\n';
  }
  tag = 0;
  for (const auto& [p, sig] : points) out << "0 " << ++tag << " 15 1\n" << next++ << ' ' << p + 1 << '\n';
  out << "$EndElements\n";
  return out.str();
}

} // namespace softmanip
