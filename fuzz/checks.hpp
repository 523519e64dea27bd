#pragma once
/// @file checks.hpp
/// The properties the libFuzzer targets check (fuzz_scene.cpp, fuzz_statics.cpp), shared with the
/// regression test that replays every input the fuzzers found (tests/regressions/). Each returns
/// "" when the input behaves as promised and a description of the finding otherwise; an exception
/// other than InputError escapes (also a finding).

#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/core/scene.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <string>

namespace softmanip::fuzz {

/// Scene text through parse_scene, validate_scene and check_statics_held. They may reject it only
/// with InputError (a message naming the JSON path). A parsed scene must also satisfy
/// validate_scene (parse_scene guarantees its invariants) and survive scene_to_json → parse_scene
/// unchanged.
inline std::string scene_finding(const std::string& text) {
  Scene scene;
  try {
    scene = parse_scene(text);
  } catch (const InputError&) {
    return ""; // rejected with a message: the expected outcome for most inputs
  }
  try {
    validate_scene(scene);
  } catch (const InputError& e) {
    return std::string("validate_scene rejects a scene parse_scene accepted: ") + e.what();
  }
  try {
    check_statics_held(scene);
  } catch (const InputError&) {
    // a body not held: a legal scene for dynamics
  }
  // Round trip on modest meshes (the parser allows up to 10 million nodes; writing those back on
  // every input would only slow the search).
  if (scene.mesh.num_nodes() <= 20000) {
    const std::string written = scene_to_json(scene);
    Scene again;
    try {
      again = parse_scene(written);
    } catch (const InputError& e) {
      return std::string("parse_scene rejects what scene_to_json wrote: ") + e.what();
    }
    if (scene_to_json(again) != written) return "the scene_to_json → parse_scene round trip differs";
  }
  return "";
}

/// Limits that keep one statics input to milliseconds.
constexpr std::size_t kMaxTriangles = 2000;
constexpr int kMaxIterations = 30;
constexpr int kMaxLoads = 4;

/// Reads parameter bytes in order; zeros once they run out.
struct ParamBytes {
  const unsigned char* p;
  std::size_t n;
  unsigned byte() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
  /// A value in [-scale, scale] (1 in 4: [-10 scale, 10 scale]), or (1 in 16) a special value.
  double value(double scale) {
    const unsigned kind = byte();
    const unsigned hi = byte(), lo = byte();
    const int raw = static_cast<std::int16_t>(static_cast<std::uint16_t>(hi << 8 | lo)); // 0 when bytes run out
    if (kind % 16 == 15) {
      constexpr double specials[] = {std::numeric_limits<double>::quiet_NaN(),
                                     std::numeric_limits<double>::infinity(),
                                     -std::numeric_limits<double>::infinity(), 1e300, -1e300, 1e-300};
      return specials[static_cast<std::size_t>(lo) % std::size(specials)];
    }
    return scale * raw / 32768.0 * (kind % 4 == 0 ? 10.0 : 1.0);
  }
};

/// Newton statics on a small scene with controls and loads from the input. The input is scene
/// JSON, optionally followed by a NUL byte and parameter bytes: the control vector u (scaled to
/// the body's size, sometimes NaN, ±inf or huge) and up to kMaxLoads extra node loads. Scenes that
/// fail to parse, are not held, or have more than kMaxTriangles triangles are skipped; Newton stops
/// after kMaxIterations iterations.
///
/// Checked (newton.hpp): solve_statics reports instead of throwing; a converged report has a
/// finite x, energy and gradient norm; a failed one leaves x unchanged and says why.
inline std::string statics_finding(const std::string& input) {
  const std::size_t nul = input.find('\0');
  Scene scene;
  try {
    scene = parse_scene(input.substr(0, nul));
    if (scene.mesh.triangles.size() > kMaxTriangles) return "";
    check_statics_held(scene);
  } catch (const InputError&) {
    return "";
  }
  ParamBytes params{reinterpret_cast<const unsigned char*>(input.data()) + (nul == std::string::npos ? input.size() : nul + 1),
                    nul == std::string::npos ? 0 : input.size() - nul - 1};

  const Eigen::VectorXd& X = scene.mesh.rest;
  const Eigen::Map<const Eigen::MatrixXd> nodes(X.data(), 2, X.size() / 2);
  const double size_scale = (nodes.rowwise().maxCoeff() - nodes.rowwise().minCoeff()).norm();
  Eigen::VectorXd u = scene.control;
  if (params.n > 0) {
    for (Eigen::Index k = 0; k < u.size(); ++k) u[k] = params.value(size_scale);
    const int loads = static_cast<int>(params.byte() % (kMaxLoads + 1));
    // Force scale: the shear modulus times the body's size (a load that strains it ~100%).
    const double force_scale = scene.material.stiffness_scale() * size_scale;
    for (int l = 0; l < loads; ++l) {
      Load load;
      const unsigned hi = params.byte(), lo = params.byte();
      load.node = static_cast<int>((hi << 8 | lo) % static_cast<unsigned>(scene.mesh.num_nodes()));
      load.force = {params.value(force_scale), params.value(force_scale)};
      scene.loads.push_back(load);
    }
  }

  const Model model = build_model(scene);
  Eigen::VectorXd x = model.rest;
  StaticsWorkspace workspace(model);
  NewtonSettings settings;
  settings.max_iterations = kMaxIterations;
  const NewtonReport report = solve_statics(model, u, x, workspace, settings);
  if (report.converged) {
    if (!x.allFinite()) return "converged with a non-finite x: " + report.message;
    if (!std::isfinite(report.energy) || !std::isfinite(report.gradient_norm))
      return "converged with a non-finite energy or gradient norm: " + report.message;
  } else {
    if (x.size() != model.rest.size() ||
        std::memcmp(x.data(), model.rest.data(), sizeof(double) * static_cast<std::size_t>(x.size())) != 0)
      return "a failed solve changed x: " + report.message;
    if (report.message.empty()) return "a failed solve without a message";
  }
  return "";
}

} // namespace softmanip::fuzz
