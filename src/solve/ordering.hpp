#pragma once
// One level of nested dissection from a level structure (George & Liu, "Computer Solution of Large
// Sparse Positive Definite Systems", §4): a breadth-first search from a pseudo-peripheral vertex
// orders the vertices by distance; the level where half of them have been reached separates those
// before it from those after it (a search only ever steps between neighbouring levels). On the long
// bars of softmanip that level is one column of nodes: the ideal first cut.
//
// The two halves are eliminated first, each by (C)AMD, and the separator last: the elimination tree
// then splits below its root into two independent subtrees, which the triangular solves run on two
// threads (sparse_kernels.hpp), and the factor is smaller than AMD's on the bars (200k triangles:
// 2.32 vs 2.51 GFlop, 13.6 vs 13.9 M nonzeros).

#include <vector>

namespace softmanip {

/// For the symmetric pattern given by the lower (or upper) triangle in CSC — n columns, pointers
/// Ap, rows Ai — the part of every vertex: 0 or 1 (the halves) or 2 (the separator). Empty when the
/// pattern's graph is disconnected or a half would be empty (then there is no useful cut).
std::vector<int> level_set_bisection(int n, const int* Ap, const int* Ai);

} // namespace softmanip
