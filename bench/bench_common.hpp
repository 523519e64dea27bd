#pragma once
// Scenes shared by the benchmarks and the FEniCSx driver: bars of aspect 10:1 (length 1, height 0.1,
// square cells), held by two end handles (every node of the first and last column, rotating about
// the column's middle-row node), under gravity — the default scene at other resolutions.

#include "softmanip/core/scene.hpp"

#include <string>
#include <vector>

namespace softmanip::bench {

struct BarSize {
  const char* name; ///< label used in benchmark names and the report ("10k" …)
  int columns, rows;
  int triangles() const { return 2 * (columns - 1) * (rows - 1); }
};

/// The sizes of the scaling study: ~1k, 10k, 100k and 400k triangles with square cells
/// (columns − 1 = 10 (rows − 1)), plus the course's 300 × 30 (17k) and the 200k bar of the
/// FEniCSx comparison.
inline const std::vector<BarSize>& scaling_sizes() {
  static const std::vector<BarSize> sizes = {
      {"1k", 71, 8}, {"10k", 221, 23}, {"17k", 300, 30}, {"100k", 701, 71}, {"200k", 1001, 101}, {"400k", 1411, 142},
  };
  return sizes;
}

/// A 1 × 0.1 bar of columns × rows nodes with the default scene's material, gravity, pins and
/// handles; features at the middle-row nodes of columns ⌊C/4⌋ and ⌊3C/4⌋ (targets at rest).
inline Scene bar_scene(int columns, int rows) {
  BarSpec bar;
  bar.columns = columns;
  bar.rows = rows;
  return softmanip::bar_scene(bar);
}

} // namespace softmanip::bench
