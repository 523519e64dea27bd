#include "solve/ordering.hpp"

#include <algorithm>

namespace softmanip {

std::vector<int> level_set_bisection(int n, const int* Ap, const int* Ai) {
  if (n < 3) return {};
  // Symmetric adjacency without the diagonal.
  std::vector<int> start(n + 1, 0);
  for (int j = 0; j < n; ++j)
    for (int k = Ap[j]; k < Ap[j + 1]; ++k)
      if (Ai[k] != j) {
        ++start[Ai[k] + 1];
        ++start[j + 1];
      }
  for (int i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<int> adjacent(start[n]), next(start.begin(), start.end() - 1);
  for (int j = 0; j < n; ++j)
    for (int k = Ap[j]; k < Ap[j + 1]; ++k)
      if (Ai[k] != j) {
        adjacent[next[Ai[k]]++] = j;
        adjacent[next[j]++] = Ai[k];
      }
  std::vector<int> level(n), queue(n);
  int reached = 0;
  // Breadth-first levels from s; returns the last vertex reached (one of the farthest).
  auto search = [&](int s) {
    std::fill(level.begin(), level.end(), -1);
    int head = 0, tail = 0;
    queue[tail++] = s;
    level[s] = 0;
    while (head < tail) {
      const int v = queue[head++];
      for (int k = start[v]; k < start[v + 1]; ++k)
        if (level[adjacent[k]] < 0) {
          level[adjacent[k]] = level[v] + 1;
          queue[tail++] = adjacent[k];
        }
    }
    reached = tail;
    return queue[tail - 1];
  };
  // Pseudo-peripheral start: the farthest vertex from the farthest vertex from 0.
  const int far = search(search(0));
  search(far);
  if (reached != n) return {};
  const int levels = level[queue[n - 1]] + 1;
  std::vector<int> count(levels, 0);
  for (int v = 0; v < n; ++v) ++count[level[v]];
  int separator = 0;
  for (int l = 0, below = 0; l < levels; ++l) {
    below += count[l];
    if (2 * below >= n) {
      separator = l;
      break;
    }
  }
  if (separator == 0 || separator == levels - 1) return {};
  std::vector<int> part(n);
  for (int v = 0; v < n; ++v) part[v] = level[v] < separator ? 0 : level[v] > separator ? 1 : 2;
  return part;
}

} // namespace softmanip
