#pragma once
/// @file core/memory_estimate.hpp
/// How much memory a statics or dynamics solve of a mesh needs, estimated from the mesh's size
/// alone, before the model, the Hessian or the factorization is allocated. The library only
/// estimates; comparing with the memory a process may use is the application's business (the
/// CLI reads /proc/meminfo and RLIMIT_AS).

#include "softmanip/core/mesh.hpp"

namespace softmanip {

/// The estimate, in bytes, by what holds the memory. N nodes, T triangles, n = 2N unknowns.
struct MemoryEstimate {
  double nodes = 0.0, triangles = 0.0;
  /// Narrow width of the mesh in nodes, w: the smaller side of the c × r node rectangle with the
  /// mesh's node count N = c·r and boundary length 2(c + r) − 4 = B, where B = 2N − T − 2 is the
  /// number of boundary edges of a triangulated disk (Euler's formula); exact for a bar, √N when
  /// no such rectangle exists (a compact shape), larger than the truth for meshes with holes.
  double width_nodes = 0.0;
  double hessian_nonzeros = 0.0; ///< lower triangle: 3 per node + 4 per edge; edges N + T − 1 (Euler, a disk)
  double factor_nonzeros = 0.0;  ///< estimate_factor_nonzeros(n, w) (linear_solver.hpp)
  double mesh_bytes = 0.0;       ///< the scene's mesh: 16 N + 12 T
  /// The Model (rest, mass, forces, pins, triangles, Dm⁻¹, areas): 44 N + 52 T, and the Hessian
  /// layout's slots: 84 T + 8 N.
  double model_bytes = 0.0;
  /// The Hessian's CSC pattern and values and the solver's copies of them (workspace matrix,
  /// remembered pattern, value scatter, permuted matrix, its construction): 52 per stored entry.
  double hessian_bytes = 0.0;
  /// The factor L: 12 bytes per nonzero (value and row index), +20% for supernode padding.
  double factor_bytes = 0.0;
  /// Newton's state and assembly scratch: about 24 vectors of n doubles, 192 N.
  double solver_bytes = 0.0;
  double total_bytes() const { return mesh_bytes + model_bytes + hessian_bytes + factor_bytes + solver_bytes; }
};

/// The estimate for a mesh with `nodes` nodes and `triangles` triangles (doubles, so that a size
/// that would overflow an int can still be estimated and refused). The memory the program and its
/// libraries hold already is not included (a caller compares with what is still available).
/// Against the peak resident memory of a whole `softmanip statics` run on bars (/usr/bin/time,
/// program and libraries included): 100000 × 3 0.40 GB estimated, 0.42 GB measured; 1000 × 100
/// 0.37 / 0.36; 300 × 300 0.33 / 0.36; 3000 × 30 0.28 / 0.27 — within about 10%.
MemoryEstimate estimate_memory(double nodes, double triangles);
/// The estimate for this mesh.
MemoryEstimate estimate_memory(const Mesh& mesh);

} // namespace softmanip
