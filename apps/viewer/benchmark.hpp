#pragma once
/// @file benchmark.hpp
/// The viewer's benchmark driver (--benchmark-frames): a scripted interaction per frame (the last
/// movable handle swings in simulate mode; in manipulate mode the targets follow the features of
/// the equilibria of that same swing, so they stay reachable), and the frame-time report. It only
/// uses the Session's public actions, so it is unit-tested without a window like the rest.

#include "session.hpp"
#include "view.hpp" // Geometry

#include "softmanip/ik/live_ik.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace softmanip::viewer {

class BenchmarkDriver {
public:
  explicit BenchmarkDriver(Session& app) : app_(app) {}
  /// The controls of the scripted swing at frame k (empty without a movable handle).
  Eigen::VectorXd swing(int frame) const;
  /// Solves the equilibria of the scripted swing for frames 0 … frames − 1 (drive does it
  /// lazily; the benchmark calls it before its first frame so that no frame pays for it).
  void prepare_path(int frames);
  /// The scripted interaction at frame k: swings the last handle (simulate mode), or (manipulate
  /// mode) moves every target along the features of the swing's equilibria for frames k <
  /// drag_frames, and holds them still after that (the settle phase).
  void drive(int frame, int drag_frames = std::numeric_limits<int>::max());

private:
  /// Forgets the path when the app's model was rebuilt since it was solved.
  void follow_model();

  Session& app_;
  std::uint64_t model_version_ = 0;
  std::vector<std::vector<Vector2d>> targets_; ///< the scripted drag's reachable targets, per frame
  Eigen::VectorXd x_;                          ///< the last of the path's equilibria
  bool failed_ = false;                        ///< the path ended (a solve failed, no movable handle)
};

/// Frame-time statistics of a benchmark run.
struct TimingStats {
  double mean = 0.0, median = 0.0, p95 = 0.0, max = 0.0;
};
TimingStats timing_stats(std::vector<double> samples);

/// One frame of a benchmark run, seconds per phase.
struct FrameSample {
  double frame = 0.0;  ///< start of this frame to start of the next
  double solver = 0.0; ///< Session::update (statics / dynamics / IK)
  double ui = 0.0;     ///< building the ImGui frame (panel, overlays) on the CPU
  double draw = 0.0;   ///< mesh vertex upload + GL draw calls (mesh and ImGui)
  double swap = 0.0;   ///< glfwSwapBuffers (a software rasterizer finishes the frame here)
  int newton = 0;      ///< Newton iterations
  double error = 0.0;  ///< manipulate: max_f ‖s_f − t_f‖ after the frame
  LiveIkFrame live;    ///< manipulate with Gauss–Newton: the live IK's sub-steps and phases
};

/// The settle phase of a manipulate benchmark: frames after the drag until the optimizer settled.
constexpr int kSettleFrames = 60;

/// Prints the benchmark's report on stdout: frame and solver times (the first frames excluded as
/// warm-up), Newton iterations, and in manipulate mode the live IK's phases, the slowest frames,
/// the tracking error and the settle phase.
void print_benchmark(const Session& app, const std::string& gl, const Geometry& g, std::vector<FrameSample> samples,
                     int drag_frames, int settled_after);

} // namespace softmanip::viewer
