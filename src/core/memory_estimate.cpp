#include "softmanip/core/memory_estimate.hpp"

#include "softmanip/solve/linear_solver.hpp"

#include <algorithm>
#include <cmath>

namespace softmanip {

MemoryEstimate estimate_memory(double nodes, double triangles) {
  MemoryEstimate e;
  const double N = std::max(nodes, 0.0), T = std::max(triangles, 0.0);
  e.nodes = N;
  e.triangles = T;
  // The c × r rectangle with c·r = N and c + r = B/2 + 2, B = 2N − T − 2 boundary edges.
  const double s = std::max(N - T / 2.0 + 1.0, 0.0); // = B/2 + 2
  const double disc = s * s - 4.0 * N;
  e.width_nodes = disc >= 0.0 ? std::clamp((s - std::sqrt(disc)) / 2.0, 2.0, std::sqrt(std::max(N, 4.0)))
                              : std::sqrt(N);
  e.hessian_nonzeros = 3.0 * N + 4.0 * std::max(N + T - 1.0, 0.0);
  e.factor_nonzeros = estimate_factor_nonzeros(2.0 * N, e.width_nodes);
  e.mesh_bytes = 16.0 * N + 12.0 * T;
  e.model_bytes = 52.0 * N + 136.0 * T;
  e.hessian_bytes = 52.0 * e.hessian_nonzeros;
  e.factor_bytes = 1.2 * 12.0 * e.factor_nonzeros;
  e.solver_bytes = 192.0 * N;
  return e;
}

MemoryEstimate estimate_memory(const Mesh& mesh) {
  return estimate_memory(static_cast<double>(mesh.num_nodes()), static_cast<double>(mesh.triangles.size()));
}

} // namespace softmanip
