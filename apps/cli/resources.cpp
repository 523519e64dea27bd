// Process-wide facts the CLI owns (the library reports, the application decides): progress lines
// on stderr, --quiet, notes, the memory check before large allocations, and out-of-memory text.

#include "cli.hpp"

#include "softmanip/solve/linear_solver.hpp"
#include "softmanip/core/memory_estimate.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

namespace softmanip::cli {

namespace {

std::atomic<bool> g_quiet{false};
std::atomic<bool> g_memory_check{true};

/// The progress line. A phase shows once the run has lasted kDelay (fast runs print nothing) and
/// is redrawn every second with the time elapsed, by a watcher thread, so that a phase that
/// blocks for minutes inside the library (an analysis, a factorization) still shows it is alive.
class ProgressLine {
public:
  static constexpr std::chrono::milliseconds kDelay{1000};

  ProgressLine() : start_(Clock::now()) {}
  ~ProgressLine() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (watcher_.joinable()) watcher_.join();
  }

  void set(const std::string& text) {
    if (!enabled()) return;
    std::lock_guard<std::mutex> lock(mutex_);
    text_ = text;
    phase_start_ = Clock::now();
    if (!watcher_.joinable()) watcher_ = std::thread([this] { watch(); });
    if (Clock::now() - start_ >= kDelay) draw_locked();
  }

  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    text_.clear();
    if (drawn_) {
      std::fputs("\r\033[K", stderr);
      std::fflush(stderr);
      drawn_ = false;
    }
  }

private:
  static bool enabled() { return !g_quiet.load() && ::isatty(STDERR_FILENO) == 1; }

  void draw_locked() {
    const double seconds = std::chrono::duration<double>(Clock::now() - phase_start_).count();
    std::fprintf(stderr, "\r\033[Ksoftmanip: %s", text_.c_str());
    if (seconds >= 1.0) std::fprintf(stderr, " [%.0f s]", seconds);
    std::fflush(stderr);
    drawn_ = true;
  }

  void watch() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      cv_.wait_for(lock, std::chrono::milliseconds(1000));
      if (!stop_ && !text_.empty() && Clock::now() - start_ >= kDelay) draw_locked();
    }
  }

  Clock::time_point start_, phase_start_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::thread watcher_;
  std::string text_;
  bool drawn_ = false;
  bool stop_ = false;
};

ProgressLine& progress_line() {
  static ProgressLine line; // started with the first phase, joined at exit
  return line;
}

std::string gigabytes(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2g GB", bytes / 1e9);
  return text;
}

/// MemAvailable of /proc/meminfo in bytes; infinity when unknown.
double memory_available() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0.0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024.0;
  return std::numeric_limits<double>::infinity();
}

/// What RLIMIT_AS (ulimit -v) leaves of the address space beyond what the process maps now.
double address_space_left() {
  rlimit limit{};
  if (::getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY)
    return std::numeric_limits<double>::infinity();
  std::ifstream statm("/proc/self/statm");
  double pages = 0.0;
  statm >> pages;
  const double used = pages * static_cast<double>(::sysconf(_SC_PAGESIZE));
  return std::max(static_cast<double>(limit.rlim_cur) - used, 0.0);
}

} // namespace

void set_quiet(bool quiet) { g_quiet.store(quiet); }
bool quiet() { return g_quiet.load(); }

void print_note(const std::string& text) {
  if (quiet()) return;
  progress_done();
  std::cerr << "softmanip: note: " << text << "\n";
}

void progress(const std::string& text) { progress_line().set(text); }
void progress_done() { progress_line().clear(); }

std::function<void(const NewtonProgress&)> newton_progress(const std::string& what) {
  if (quiet() || ::isatty(STDERR_FILENO) != 1) return {};
  return [what](const NewtonProgress& p) {
    std::ostringstream s;
    s << what << ": Newton iteration " << p.iteration << " of at most " << p.max_iterations
      << ", |grad E| = " << format_sci(p.gradient_norm) << " (converged at " << format_sci(p.threshold) << ")";
    if (p.first_analysis) s << ", symbolic analysis and first factorization";
    progress(s.str());
  };
}

void set_memory_check(bool on) { g_memory_check.store(on); }

bool address_space_limited() {
  rlimit limit{};
  return ::getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY;
}

void check_memory(const Scene& scene) {
  if (!g_memory_check.load()) return;
  const MemoryEstimate e = estimate_memory(scene.mesh);
  const double available = memory_available(), left = address_space_left();
  const double usable = std::min(available, left);
  if (!(e.total_bytes() > usable)) return;
  std::string where = "/mesh/triangles", what;
  std::ostringstream t;
  t.precision(3);
  t << e.triangles;
  if (scene.bar) {
    const BarSpec& b = *scene.bar;
    where = b.columns >= b.rows ? "/mesh/bar/columns" : "/mesh/bar/rows";
    what = "a " + std::to_string(b.columns) + " × " + std::to_string(b.rows) + " bar has " + t.str() + " triangles";
  } else {
    what = "a mesh of " + t.str() + " triangles";
  }
  const std::string limit = left < available ? " (the address-space limit, ulimit -v)" : " (MemAvailable)";
  throw OutOfMemoryError(where + ": " + what + " and needs about " + gigabytes(e.total_bytes()) +
                             " (factor of the Hessian about " + gigabytes(e.factor_bytes) + "); this machine has " +
                             gigabytes(usable) + " available" + limit,
                         e.total_bytes());
}

std::string out_of_memory_text(const std::exception& e) {
  if (dynamic_cast<const OutOfMemoryError*>(&e)) return e.what();
  return std::string("out of memory: ") + e.what() +
         " (the run needs more memory than is available; a smaller mesh, fewer kept frames or a higher memory "
         "limit may help)";
}

} // namespace softmanip::cli
