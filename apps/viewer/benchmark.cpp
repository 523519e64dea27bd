// The viewer's benchmark driver and its report (see benchmark.hpp).

#include "benchmark.hpp"

#include "softmanip/render/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace softmanip::viewer {

void BenchmarkDriver::follow_model() {
  if (app_.model_version() == model_version_) return;
  model_version_ = app_.model_version();
  targets_.clear();
  x_.resize(0);
  failed_ = false;
}

Eigen::VectorXd BenchmarkDriver::swing(int frame) const {
  // The last movable handle swings: a translation and a turn of half a radian, period 120 frames.
  const Model& model = app_.model();
  int h = model.num_handles() - 1;
  while (h >= 0 && !app_.handle_movable(h))
    --h;
  if (h < 0) return {};
  const double extent = app_.arrow_length() / kArrowLengthFraction;
  const double s = 2.0 * std::numbers::pi * frame / 120.0;
  const ControlLayout::HandleSlots& slots = model.controls.handles[h];
  const int m = model.num_controls();
  const Scene& scene = app_.scene();
  const Eigen::VectorXd u0 = model.controls.project(
      scene.control.size() == m ? scene.control : Eigen::VectorXd(Eigen::VectorXd::Zero(m)));
  Eigen::VectorXd u = u0;
  u.segment<2>(slots.translation) += extent * Vector2d(-0.05 * (1.0 - std::cos(s)), 0.08 * std::sin(s));
  u[slots.angle] += 0.5 * std::sin(s);
  return model.controls.project(u);
}

void BenchmarkDriver::prepare_path(int frames) {
  follow_model();
  if (static_cast<int>(targets_.size()) >= frames || failed_) return;
  // Statics along the swing, warm-started frame to frame, in a copy of the workspace (the
  // analysis is shared; the viewer's own factorization is left alone).
  StaticsWorkspace ws(app_.workspace());
  Eigen::VectorXd x = x_.size() == app_.x().size() ? x_ : app_.x();
  for (int k = static_cast<int>(targets_.size()); k < frames; ++k) {
    const Eigen::VectorXd u = swing(k);
    if (u.size() == 0) {
      failed_ = true;
      return;
    }
    NewtonSettings settings = app_.newton_settings();
    settings.budget = {};
    const SteppedStatics r = solve_statics_in_steps(app_.model(), u, x, ws, k == 0 ? 4 : 1, settings);
    if (!r.converged) { // the path ends here; its targets hold
      failed_ = true;
      return;
    }
    std::vector<Vector2d> t;
    for (const Feature& f : app_.scene().features) t.push_back(f.position(x));
    targets_.push_back(std::move(t));
    x_ = x;
  }
}

void BenchmarkDriver::drive(int frame, int drag_frames) {
  if (app_.mode() == Mode::simulate) {
    const Eigen::VectorXd u = swing(frame);
    if (u.size() > 0) app_.set_control(u);
    return;
  }
  if (app_.targets().empty()) return;
  const int k = std::min(frame, drag_frames - 1);
  prepare_path(k + 1);
  if (targets_.empty()) return;
  const std::vector<Vector2d>& t = targets_[std::min<std::size_t>(k, targets_.size() - 1)];
  for (std::size_t f = 0; f < t.size(); ++f)
    if (app_.targets()[f] != t[f]) app_.set_target(static_cast<int>(f), t[f]);
}

TimingStats timing_stats(std::vector<double> v) {
  TimingStats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v)
    sum += x;
  const size_t n = v.size();
  s.mean = sum / static_cast<double>(n);
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.p95 = v[std::min(n - 1, static_cast<size_t>(std::ceil(0.95 * static_cast<double>(n))) - 1)];
  s.max = v.back();
  return s;
}


void print_benchmark(const Session& app, const std::string& gl, const Geometry& g, std::vector<FrameSample> samples,
                     int drag_frames, int settled_after) {
  samples.pop_back(); // the last frame's length is not known
  // The settle phase (manipulate mode) is reported apart from the drag.
  std::vector<FrameSample> settle;
  if (app.mode() == Mode::manipulate && static_cast<int>(samples.size()) > drag_frames) {
    settle.assign(samples.begin() + drag_frames, samples.end());
    samples.resize(static_cast<std::size_t>(drag_frames));
  }
  const size_t warmup = samples.size() >= 20 ? 5 : 0;
  samples.erase(samples.begin(), samples.begin() + static_cast<long>(warmup));
  auto stats = [&](double FrameSample::*field) {
    std::vector<double> v;
    for (const FrameSample& f : samples) v.push_back(1e3 * f.*field);
    return timing_stats(std::move(v));
  };
  const TimingStats fs = stats(&FrameSample::frame), ss = stats(&FrameSample::solver);
  const TimingStats us = stats(&FrameSample::ui), ds = stats(&FrameSample::draw), ws = stats(&FrameSample::swap);
  double it_sum = 0;
  int it_max = 0;
  for (const FrameSample& f : samples) {
    it_sum += f.newton;
    it_max = std::max(it_max, f.newton);
  }
  const Model& m = app.model();
  const char* what = app.mode() == Mode::manipulate ? "manipulate (IK, scripted target motion)"
                     : app.dynamics()               ? "simulate (implicit Euler, scripted handle motion)"
                                                    : "simulate (live statics, scripted handle motion)";
  std::printf("softmanip-viewer benchmark: %s\n", app.scene_name().c_str());
  std::printf("  mesh: %d triangles, %d nodes; %s\n", static_cast<int>(m.triangles.size()), m.num_nodes, what);
  std::printf("  window %gx%g, framebuffer %gx%g, content scale %g, vsync off; %s\n", g.window_size.x(),
              g.window_size.y(), g.framebuffer_size.x(), g.framebuffer_size.y(), g.content_scale.x(), gl.c_str());
  std::printf("  frames measured: %zu (first %zu excluded as warm-up)\n", samples.size(), warmup);
  std::printf("  frame time  [ms]: mean %.2f  median %.2f  p95 %.2f  max %.2f\n", fs.mean, fs.median, fs.p95, fs.max);
  std::printf("  solver time [ms]: mean %.2f  median %.2f  p95 %.2f  max %.2f\n", ss.mean, ss.median, ss.p95, ss.max);
  std::printf("  solver share of frame time: %.0f%%\n", fs.mean > 0 ? 100.0 * ss.mean / fs.mean : 0.0);
  std::printf("  other phases, mean [ms]: ui %.2f, upload + draw calls %.2f, swap %.2f, rest %.2f\n", us.mean, ds.mean,
              ws.mean, fs.mean - ss.mean - us.mean - ds.mean - ws.mean);
  std::vector<double> its;
  for (const FrameSample& f : samples) its.push_back(f.newton);
  const TimingStats is = timing_stats(its);
  std::printf("  Newton iterations per frame: mean %.2f, median %.0f, p95 %.0f, max %d; failed solves: %d\n",
              samples.empty() ? 0.0 : it_sum / static_cast<double>(samples.size()), is.median, is.p95, it_max,
              app.status().failures);
  if (app.mode() != Mode::manipulate) return;
  double sub = 0, fac = 0, bg = 0, tn = 0, ts = 0, tg = 0, tp = 0, err = 0;
  for (const FrameSample& f : samples) {
    sub += f.live.substeps;
    fac += f.live.factorizations;
    bg += f.live.background_factorizations;
    tn += f.live.timings.newton;
    ts += f.live.timings.sensitivity;
    tg += f.live.timings.gauss_newton;
    tp += f.live.timings.predictor;
    err = std::max(err, f.error);
  }
  const double n = std::max<double>(1.0, static_cast<double>(samples.size()));
  std::printf("  live IK per frame: %.2f sub-steps, %.2f factorizations in the frame, %.2f taken over from the "
              "worker thread; mean [ms]: Newton %.2f, sensitivity %.2f, Gauss-Newton %.2f, predictor %.2f\n",
              sub / n, fac / n, bg / n, 1e3 * tn / n, 1e3 * ts / n, 1e3 * tg / n, 1e3 * tp / n);
  // The slowest frames and what they did: where the tail of the distribution comes from.
  std::vector<std::size_t> order(samples.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return samples[a].solver > samples[b].solver; });
  std::printf("  slowest frames:");
  for (std::size_t k = 0; k < std::min<std::size_t>(3, order.size()); ++k) {
    const FrameSample& f = samples[order[k]];
    std::printf(" #%zu %.1f ms (%d sub-steps, %d factorizations, %d taken over; Newton %.1f, sensitivity %.1f)%s",
                order[k] + warmup, 1e3 * f.solver, f.live.substeps, f.live.factorizations,
                f.live.background_factorizations, 1e3 * f.live.timings.newton, 1e3 * f.live.timings.sensitivity,
                k + 1 < 3 ? ";" : "");
  }
  std::printf("\n");
  const double size = m.rest.maxCoeff() - m.rest.minCoeff();
  std::printf("  tracking: largest feature-target distance after a drag frame %.3g (%.2g of the body's extent)\n", err,
              size > 0 ? err / size : 0.0);
  std::vector<double> settle_solver;
  for (const FrameSample& f : settle) settle_solver.push_back(1e3 * f.solver);
  const TimingStats st = timing_stats(settle_solver);
  std::printf("  settle phase (targets held): %zu frames, solver time [ms]: mean %.2f  p95 %.2f  max %.2f\n",
              settle.size(), st.mean, st.p95, st.max);
  if (settled_after >= 0)
    std::printf("settled: O = %.3g after %d frames\n", app.target_objective(), settled_after);
  else
    std::printf("not settled: O = %.3g after %d frames (%s)\n", app.target_objective(), kSettleFrames,
                app.ik_status().message.c_str());
}


} // namespace softmanip::viewer
