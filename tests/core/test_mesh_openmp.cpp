// Gmsh's initialization sets the calling thread's OpenMP thread count to 1; reading or meshing
// through softmanip must leave the caller's count as it was (compiled with OpenMP, unlike test_core).

#include "softmanip/io/mesh_io.hpp"

#include <gtest/gtest.h>
#include <omp.h>

namespace softmanip {
namespace {

TEST(GmshSession, TheCallersOpenMpThreadCountIsKept) {
  omp_set_num_threads(3);
  const ImportedMesh m = mesh_outline(Outline{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}, {}, 0.2}, "/mesh");
  EXPECT_GT(m.mesh.num_triangles(), 10);
  EXPECT_EQ(omp_get_max_threads(), 3);
  int team = 0;
#pragma omp parallel
  {
#pragma omp single
    team = omp_get_num_threads();
  }
  EXPECT_EQ(team, 3);
}

} // namespace
} // namespace softmanip
