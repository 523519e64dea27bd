#pragma once
/// @file solve/app_solver.hpp
/// Process-wide solver settings for applications: target softmanip::app_solver, linked by
/// softmanip's CLI, viewer, benchmarks and validation report — never by the library softmanip,
/// which changes no process-wide setting and defines no OpenMP, BLAS or libc symbol on its own.
/// A program that embeds softmanip gets correct solves without this; it links it only if it wants
/// the applications' measured speed and owns its process.
///
/// Serial CHOLMOD regions. Debian's CHOLMOD 3.0 is compiled with OpenMP and opens a parallel
/// region with a fixed team of CHOLMOD_OMP_NUM_THREADS = 4 for almost every supernode (to zero or
/// copy it); each region costs libgomp a futex system call, even with a team of one, and that made
/// a numeric factorization several times slower than its arithmetic on the 2-core development
/// machine (bench/performance_notes.md, change 22). CHOLMOD 3.0 has no setting for it
/// (Common->nthreads_max came with CHOLMOD 4). This target defines, in the executable and ahead of
/// libgomp, the three OpenMP symbols libcholmod imports: GOMP_parallel (the entry point GCC emits
/// for `#pragma omp parallel`), omp_get_num_threads and omp_get_thread_num. A region opened by
/// libcholmod's code (checked by the return address) runs its body directly on the calling thread,
/// and while it runs the two queries answer 1 and 0 on that thread: exactly what a team of one
/// computes, on any thread — a plain one, a TBB worker, or a thread of a caller's
/// `#pragma omp parallel` team (where libgomp's answers would be the caller's team's, and CHOLMOD's
/// bodies, which split their loops by them, would compute only part of the work). Every other
/// call — regions and queries from any other code — goes to libgomp unchanged.

namespace softmanip {

/// Turns the serial running of CHOLMOD's OpenMP regions on or off (default off until called).
/// Returns whether it is in effect: on, and this target's three definitions are the ones the
/// process resolves (not the case if this target is in a shared object loaded after libgomp, e.g.
/// into a Python process, or without libgomp and libcholmod in the process; the regions then stay
/// libgomp's, which is slower but correct).
bool set_cholmod_serial_openmp(bool serial);
/// Whether the serial running is on and in effect.
bool cholmod_serial_openmp();

/// CHOLMOD's OpenMP regions seen on the calling thread since it started, by this target's
/// GOMP_parallel: run serially, and forwarded to libgomp (while off; this count also includes
/// regions of code other than CHOLMOD, which are always forwarded).
struct CholmodOpenMpRegions {
  long serial = 0, forwarded = 0;
};
CholmodOpenMpRegions cholmod_openmp_regions_on_this_thread();

/// The applications' set-up, once at start (before other threads are started): the BLAS at
/// `blas_threads` threads (set_blas_threads; the environment variable SOFTMANIP_BLAS_THREADS
/// overrides it, 0 leaves the BLAS's own choice) and CHOLMOD's regions serial
/// (SOFTMANIP_CHOLMOD_OPENMP=1 keeps libgomp's, to measure the difference).
void use_application_solver_settings(int blas_threads = 1);

} // namespace softmanip
