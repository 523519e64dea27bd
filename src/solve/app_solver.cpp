// The applications' process-wide solver settings (softmanip/app_solver.hpp): target
// softmanip::app_solver, never part of the library softmanip. Defines GOMP_parallel.

#include "softmanip/app_solver.hpp"

#include "softmanip/linear_solver.hpp"

#include <dlfcn.h>
#include <link.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

extern "C" void GOMP_parallel(void (*fn)(void*), void* data, unsigned num_threads, unsigned flags);

namespace {

using Parallel = void (*)(void (*)(void*), void*, unsigned, unsigned);
using Level = int (*)();

// Set once by set_cholmod_serial_openmp(true) before g_serial is stored (release); read after
// g_serial is loaded (acquire).
std::uintptr_t g_cholmod_begin = 0, g_cholmod_end = 0; // libcholmod's executable segment
Level g_level = nullptr;                               // libgomp's omp_get_level
std::atomic<bool> g_serial{false};
thread_local long t_serial = 0, t_forwarded = 0;

/// libgomp's GOMP_parallel (the next definition after the executable's).
Parallel next_parallel() {
  static const Parallel next = reinterpret_cast<Parallel>(dlsym(RTLD_NEXT, "GOMP_parallel"));
  return next;
}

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

/// Whether this file's GOMP_parallel is the one the process resolves, and libgomp and libcholmod
/// are there to serve it.
bool ready() {
  static std::once_flag once;
  static bool ok = false;
  std::call_once(once, [] {
    dl_iterate_phdr(find_cholmod, nullptr);
    g_level = reinterpret_cast<Level>(dlsym(RTLD_DEFAULT, "omp_get_level"));
    ok = g_cholmod_end != 0 && g_level && next_parallel() &&
         dlsym(RTLD_DEFAULT, "GOMP_parallel") == reinterpret_cast<void*>(&GOMP_parallel);
  });
  return ok;
}

} // namespace

extern "C" void GOMP_parallel(void (*fn)(void*), void* data, unsigned num_threads, unsigned flags) {
  if (g_serial.load(std::memory_order_acquire)) {
    const auto caller = reinterpret_cast<std::uintptr_t>(__builtin_return_address(0));
    if (caller >= g_cholmod_begin && caller < g_cholmod_end && g_level() == 0) {
      ++t_serial;
      fn(data); // a team of one, on this thread
      return;
    }
  }
  ++t_forwarded;
  if (const Parallel next = next_parallel())
    next(fn, data, num_threads, flags);
  else
    fn(data); // no OpenMP runtime behind us: a team of one is the only correct answer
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
