// The active set and the step on the free controls (box_steps.hpp).

#include "ik/box_steps.hpp"

#include <Eigen/Cholesky>
#include <algorithm>

namespace softmanip {

std::vector<bool> active_set(const ControlLayout& box, const Eigen::VectorXd& u, const Eigen::VectorXd& g) {
  std::vector<bool> active(u.size(), false);
  for (Eigen::Index i = 0; i < u.size(); ++i)
    active[i] = (u[i] <= box.lower[i] && g[i] > 0) || (u[i] >= box.upper[i] && g[i] < 0);
  return active;
}

bool any_active(const std::vector<bool>& v) { return std::find(v.begin(), v.end(), true) != v.end(); }

Eigen::VectorXd free_part(const Eigen::VectorXd& v, const std::vector<bool>& active) {
  Eigen::VectorXd out = v;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (active[i]) out[i] = 0.0;
  return out;
}

Eigen::VectorXd solve_free(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::vector<bool>& active) {
  if (!any_active(active)) return -A.ldlt().solve(b);
  std::vector<Eigen::Index> free;
  for (Eigen::Index i = 0; i < b.size(); ++i)
    if (!active[i]) free.push_back(i);
  Eigen::VectorXd du = Eigen::VectorXd::Zero(b.size());
  if (free.empty()) return du;
  const Eigen::Index n = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd Af(n, n);
  Eigen::VectorXd bf(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    bf[i] = b[free[i]];
    for (Eigen::Index j = 0; j < n; ++j) Af(i, j) = A(free[i], free[j]);
  }
  const Eigen::VectorXd df = -Af.ldlt().solve(bf);
  for (Eigen::Index i = 0; i < n; ++i) du[free[i]] = df[i];
  return du;
}

} // namespace softmanip
