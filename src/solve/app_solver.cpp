// The applications' process-wide solver settings (softmanip/solve/app_solver.hpp): target
// softmanip::app_solver, never part of the library softmanip. Defines GOMP_parallel,
// omp_get_num_threads and omp_get_thread_num (the three OpenMP symbols libcholmod imports).

#include "softmanip/solve/app_solver.hpp"

#include "softmanip/solve/linear_solver.hpp"

#include <dlfcn.h>
#include <link.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

extern "C" {
void GOMP_parallel(void (*fn)(void*), void* data, unsigned num_threads, unsigned flags);
int omp_get_num_threads();
int omp_get_thread_num();
}

namespace {

using Parallel = void (*)(void (*)(void*), void*, unsigned, unsigned);
using Query = int (*)();

// Set once by set_cholmod_serial_openmp(true) before g_serial is stored (release); read after
// g_serial is loaded (acquire).
std::uintptr_t g_cholmod_begin = 0, g_cholmod_end = 0; // libcholmod's executable segment
std::atomic<bool> g_serial{false};
thread_local bool t_in_serial_region = false; // running a CHOLMOD region's body as a team of one
thread_local long t_serial = 0, t_forwarded = 0;

/// libgomp's definitions (the next after the executable's).
template <class F>
F next(const char* name) {
  return reinterpret_cast<F>(dlsym(RTLD_NEXT, name));
}
Parallel next_parallel() {
  static const Parallel f = next<Parallel>("GOMP_parallel");
  return f;
}
Query next_num_threads() {
  static const Query f = next<Query>("omp_get_num_threads");
  return f;
}
Query next_thread_num() {
  static const Query f = next<Query>("omp_get_thread_num");
  return f;
}
bool resolves_here(const char* name, void* ours) { return dlsym(RTLD_DEFAULT, name) == ours; }

/// The executable segment of the loaded libcholmod, found by name (its functions' addresses may be
/// PLT entries of the executable).
int find_cholmod(dl_phdr_info* info, size_t, void*) {
  const char* name = info->dlpi_name;
  if (!name || !std::strstr(name, "libcholmod")) return 0;
  for (int k = 0; k < info->dlpi_phnum; ++k) {
    const ElfW(Phdr)& ph = info->dlpi_phdr[k];
    if (ph.p_type != PT_LOAD || !(ph.p_flags & PF_X)) continue;
    const std::uintptr_t begin = info->dlpi_addr + ph.p_vaddr;
    if (g_cholmod_end == 0) g_cholmod_begin = begin;
    g_cholmod_begin = std::min(g_cholmod_begin, begin);
    g_cholmod_end = std::max<std::uintptr_t>(g_cholmod_end, begin + ph.p_memsz);
  }
  return 1;
}

/// Whether this file's three definitions are the ones the process resolves (all or none: they are
/// in one object), and libgomp and libcholmod are there.
bool ready() {
  static std::once_flag once;
  static bool ok = false;
  std::call_once(once, [] {
    dl_iterate_phdr(find_cholmod, nullptr);
    ok = g_cholmod_end != 0 && next_parallel() && next_num_threads() && next_thread_num() &&
         resolves_here("GOMP_parallel", reinterpret_cast<void*>(&GOMP_parallel)) &&
         resolves_here("omp_get_num_threads", reinterpret_cast<void*>(&omp_get_num_threads)) &&
         resolves_here("omp_get_thread_num", reinterpret_cast<void*>(&omp_get_thread_num));
  });
  return ok;
}

} // namespace

extern "C" void GOMP_parallel(void (*fn)(void*), void* data, unsigned num_threads, unsigned flags) {
  if (g_serial.load(std::memory_order_acquire)) {
    const auto caller = reinterpret_cast<std::uintptr_t>(__builtin_return_address(0));
    if (caller >= g_cholmod_begin && caller < g_cholmod_end) {
      ++t_serial;
      const bool outer = t_in_serial_region;
      t_in_serial_region = true; // the body asks for its team: one thread, number 0
      fn(data);
      t_in_serial_region = outer;
      return;
    }
  }
  ++t_forwarded;
  if (const Parallel f = next_parallel())
    f(fn, data, num_threads, flags);
  else
    fn(data); // no OpenMP runtime behind us: a team of one is the only correct answer
}

// Inside a serialized region the answers of a team of one, as libgomp gives them in a real
// (nested) team of one; everywhere else libgomp's own.
extern "C" int omp_get_num_threads() {
  if (t_in_serial_region) return 1;
  const Query f = next_num_threads();
  return f ? f() : 1;
}
extern "C" int omp_get_thread_num() {
  if (t_in_serial_region) return 0;
  const Query f = next_thread_num();
  return f ? f() : 0;
}

namespace softmanip {

bool set_cholmod_serial_openmp(bool serial) {
  const bool on = serial && ready();
  g_serial.store(on, std::memory_order_release);
  return on;
}

bool cholmod_serial_openmp() { return g_serial.load(std::memory_order_acquire); }

CholmodOpenMpRegions cholmod_openmp_regions_on_this_thread() { return {t_serial, t_forwarded}; }

void use_application_solver_settings(int blas_threads) {
  if (const char* v = std::getenv("SOFTMANIP_BLAS_THREADS")) blas_threads = std::max(0, std::atoi(v));
  if (blas_threads > 0) set_blas_threads(blas_threads);
  const char* openmp = std::getenv("SOFTMANIP_CHOLMOD_OPENMP");
  set_cholmod_serial_openmp(!(openmp && std::string(openmp) == "1"));
}

} // namespace softmanip
