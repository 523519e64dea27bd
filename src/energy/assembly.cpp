// Layer 3 of the energy: local-to-global assembly of every term into one value, one gradient vector
// and the values of one fixed-pattern CSC Hessian (slots precomputed by make_hessian_layout).
// Large meshes run the element loops in parallel with TBB, with results bitwise independent of the
// number of threads: elements are processed color by color (a color's elements share no node, so
// each gradient entry and Hessian slot receives at most one addition per color, and the colors come
// in a fixed order), and energies are summed in fixed chunks (chunked_sum).

#include "softmanip/energy/energy.hpp"

#include "energy/actuator_terms.hpp"
#include "energy/pins.hpp"
#include "energy/triangle.hpp"

#include <Eigen/Eigenvalues>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

namespace softmanip {

const char* term_name(EnergyTerm t) {
  switch (t) {
  case term_elastic: return "elastic";
  case term_pins: return "pins";
  case term_external: return "external";
  case term_inertia: return "inertia";
  case term_actuators: return "actuators";
  default: return "total";
  }
}

/// Elements grouped by color: color c is order[color_begin[c] .. color_begin[c+1]).
struct AssemblyPlan {
  std::vector<int> order;
  std::vector<int> color_begin;
};

namespace {

Vector6d gather(const Eigen::VectorXd& x, const std::array<int, 3>& t) {
  Vector6d q;
  q << node(x, t[0]), node(x, t[1]), node(x, t[2]);
  return q;
}

/// Energies are summed in chunks of this many terms, each chunk in index order, then the chunk sums
/// in chunk order: a fixed summation tree whatever the number of threads.
constexpr size_t kSumChunk = 2048;

/// Σ_{i<n} term(i) in the fixed chunked order; +∞ as soon as a term is not finite. Chunks run in
/// parallel when there is more than one.
template <class Term>
double chunked_sum(size_t n, const Term& term) {
  const size_t chunks = (n + kSumChunk - 1) / kSumChunk;
  auto chunk_sum = [&](size_t c) {
    double sum = 0.0;
    for (size_t i = c * kSumChunk, end = std::min(n, (c + 1) * kSumChunk); i < end; ++i) {
      const double v = term(i);
      if (!std::isfinite(v)) return std::numeric_limits<double>::infinity();
      sum += v;
    }
    return sum;
  };
  if (chunks <= 1) return chunks ? chunk_sum(0) : 0.0;
  std::vector<double> sums(chunks);
  tbb::parallel_for(size_t(0), chunks, [&](size_t c) { sums[c] = chunk_sum(c); });
  double E = 0.0;
  for (double v : sums) {
    if (!std::isfinite(v)) return std::numeric_limits<double>::infinity();
    E += v;
  }
  return E;
}

/// Runs f(e) for every element, color by color; the elements of one color in parallel. No two
/// elements of a color share a node, so they never write the same gradient entry or Hessian slot.
template <class F>
void for_each_element_by_color(const AssemblyPlan& plan, const F& f) {
  for (size_t c = 0; c + 1 < plan.color_begin.size(); ++c)
    tbb::parallel_for(tbb::blocked_range<int>(plan.color_begin[c], plan.color_begin[c + 1], 256),
                      [&](const tbb::blocked_range<int>& r) {
                        for (int k = r.begin(); k != r.end(); ++k) f(plan.order[k]);
                      });
}

/// Replaces a symmetric matrix by its projection onto the PSD cone (an actuator element's Hessian
/// under Definiteness::project_elements).
void project_psd_in_place(Eigen::MatrixXd& A) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
  if (eig.eigenvalues().minCoeff() >= 0.0) return;
  A = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() * eig.eigenvectors().transpose();
}

void add_triangle_gradient(const Model& model, const Eigen::VectorXd& x, double scale, size_t e, Eigen::VectorXd& g) {
  const auto& t = model.triangles[e];
  const Vector6d ge = triangle_gradient(gather(x, t), model.Dm_inv[e], model.area[e], model.triangle_material(e));
  for (int a = 0; a < 3; ++a) g.segment<2>(2 * t[a]) += scale * ge.segment<2>(2 * a);
}

} // namespace

namespace {

/// Greedy coloring in element order: each element takes the lowest color unused at its 3 nodes.
/// A node lies in few triangles (6 on the bars), so this uses few colors; more than 64 would need
/// a node of degree > 64 and falls back to serial assembly.
std::shared_ptr<const AssemblyPlan> make_plan(const Model& model) {
  const size_t n = model.triangles.size();
  if (n < static_cast<size_t>(kParallelAssemblyTriangles)) return nullptr;
  std::vector<uint64_t> used(model.num_nodes, 0);
  std::vector<int> color(n);
  int num_colors = 0;
  for (size_t e = 0; e < n; ++e) {
    const auto& t = model.triangles[e];
    const uint64_t taken = used[t[0]] | used[t[1]] | used[t[2]];
    if (taken == ~uint64_t(0)) return nullptr;
    const int c = std::countr_one(taken);
    color[e] = c;
    for (int a = 0; a < 3; ++a) used[t[a]] |= uint64_t(1) << c;
    num_colors = std::max(num_colors, c + 1);
  }
  auto plan = std::make_shared<AssemblyPlan>();
  plan->color_begin.assign(num_colors + 1, 0);
  for (int c : color) ++plan->color_begin[c + 1];
  for (int c = 0; c < num_colors; ++c) plan->color_begin[c + 1] += plan->color_begin[c];
  plan->order.resize(n);
  std::vector<int> next(plan->color_begin.begin(), plan->color_begin.end() - 1);
  for (size_t e = 0; e < n; ++e) plan->order[next[color[e]]++] = static_cast<int>(e);
  return plan;
}

} // namespace

double elastic_energy(const Model& model, const Eigen::VectorXd& x) {
  return chunked_sum(model.triangles.size(), [&](size_t e) {
    return triangle_energy(gather(x, model.triangles[e]), model.Dm_inv[e], model.area[e], model.triangle_material(e));
  });
}

void add_elastic_gradient(const Model& model, const Eigen::VectorXd& x, double scale, Eigen::VectorXd& g) {
  for (size_t e = 0; e < model.triangles.size(); ++e) add_triangle_gradient(model, x, scale, e, g);
}

Energy::Energy(const Model& model, const HessianLayout& layout, const Eigen::VectorXd& u, const Inertia* inertia,
               unsigned terms)
    : model_(model), layout_(layout), u_(u), anchors_(pin_anchors(model, u)), inertia_(inertia), terms_(terms),
      plan_(make_plan(model)) {
  assert(u.size() == model.num_controls());
  assert(model.material_model && "the Model comes from build_model");
  if (!inertia_) terms_ &= ~unsigned(term_inertia);
  if (model.actuators.empty()) terms_ &= ~unsigned(term_actuators);
}

Energy Energy::restricted(unsigned terms) const {
  Energy e = *this;
  e.terms_ = terms;
  e.penalty_pins_ = false;
  if (!inertia_) e.terms_ &= ~unsigned(term_inertia);
  if (model_.actuators.empty()) e.terms_ &= ~unsigned(term_actuators);
  return e;
}

double Energy::value(const Eigen::VectorXd& x) const {
  assert(x.size() == model_.num_dofs());
  double E = 0.0;
  if (terms_ & term_elastic) {
    E = elastic_energy(model_, x);
    if (!std::isfinite(E)) return E;
  }
  if ((terms_ & term_pins) && !exact_pins())
    for (size_t j = 0; j < model_.pins.size(); ++j)
      E += pin_energy(node(x, model_.pins[j].node), anchors_.segment<2>(2 * j), model_.pin_stiffness);
  if (terms_ & term_external) E -= model_.external_force.dot(x);
  if (terms_ & term_actuators)
    for_each_actuator_element(model_, x, u_, false, false, false,
                              [&](size_t, int, const std::vector<int>&, const ElementEval& ev) { E += ev.value; });
  if (terms_ & term_inertia) {
    const double h2 = inertia_->timestep * inertia_->timestep;
    E += chunked_sum(model_.num_nodes, [&](size_t i) {
      return 0.5 * model_.mass[i] / h2 * (node(x, i) - node(inertia_->predicted, i)).squaredNorm();
    });
  }
  return E;
}

void Energy::gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
  g.setZero(model_.num_dofs());
  if (terms_ & term_elastic) {
    if (plan_)
      for_each_element_by_color(*plan_, [&](int e) { add_triangle_gradient(model_, x, 1.0, e, g); });
    else
      add_elastic_gradient(model_, x, 1.0, g);
  }
  if ((terms_ & term_pins) && !exact_pins())
    for (size_t j = 0; j < model_.pins.size(); ++j) {
      const int i = model_.pins[j].node;
      g.segment<2>(2 * i) += pin_gradient(node(x, i), anchors_.segment<2>(2 * j), model_.pin_stiffness);
    }
  if (terms_ & term_external) g -= model_.external_force;
  if (terms_ & term_actuators)
    for_each_actuator_element(model_, x, u_, true, false, false,
                              [&](size_t, int, const std::vector<int>& nodes, const ElementEval& ev) {
                                for (size_t i = 0; i < nodes.size(); ++i)
                                  g.segment<2>(2 * nodes[i]) += ev.gradient.segment<2>(2 * i);
                              });
  if (terms_ & term_inertia) {
    const double h2 = inertia_->timestep * inertia_->timestep;
    for (int i = 0; i < model_.num_nodes; ++i)
      g.segment<2>(2 * i) += model_.mass[i] / h2 * (node(x, i) - node(inertia_->predicted, i));
  }
  if (exact_pins())
    for (const Pin& pin : model_.pins) g.segment<2>(2 * pin.node).setZero();
}

bool Energy::exact_pins() const {
  return model_.pin_mode == PinMode::exact && (terms_ & term_pins) && !penalty_pins_;
}

Energy Energy::with_penalty_pins() const {
  Energy e = *this;
  e.penalty_pins_ = true;
  return e;
}

void Energy::place_pinned(Eigen::VectorXd& x) const {
  for (size_t j = 0; j < model_.pins.size(); ++j) x.segment<2>(2 * model_.pins[j].node) = anchors_.segment<2>(2 * j);
}

void Energy::hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>& H, bool project) const {
  assert(H.nonZeros() == layout_.matrix.nonZeros() && H.isCompressed());
  double* val = H.valuePtr();
  std::fill(val, val + H.nonZeros(), 0.0);
  if (terms_ & term_elastic) {
    // Straight into the CSC values through the precomputed slots: no search, no allocation.
    // One material (no regions): the density read once, as before regions existed.
    const MaterialModel* single = model_.triangle_region.empty() ? model_.material_model.get() : nullptr;
    auto add_element = [&](size_t e) {
      const Matrix6d He = triangle_hessian(gather(x, model_.triangles[e]), model_.Dm_inv[e], model_.area[e],
                                           single ? *single : model_.triangle_material(e), project);
      const auto& slots = layout_.triangle_slots[e];
      int k = 0;
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b <= a; ++b) val[slots[k++]] += He(a, b);
    };
    if (plan_)
      for_each_element_by_color(*plan_, add_element);
    else
      for (size_t e = 0; e < model_.triangles.size(); ++e) add_element(e);
  }
  if ((terms_ & term_pins) && !exact_pins())
    for (const Pin& pin : model_.pins) {
      val[layout_.diagonal_slots[2 * pin.node]] += model_.pin_stiffness;
      val[layout_.diagonal_slots[2 * pin.node + 1]] += model_.pin_stiffness;
    }
  if (terms_ & term_actuators)
    for_each_actuator_element(model_, x, u_, false, true, false,
                              [&](size_t a, int e, const std::vector<int>&, ElementEval& ev) {
                                if (project) project_psd_in_place(ev.hessian);
                                const std::vector<int>& slots = layout_.actuator_slots[a][e];
                                const Eigen::Index s = ev.hessian.rows();
                                for (Eigen::Index i = 0; i < s; ++i)
                                  for (Eigen::Index j = 0; j < s; ++j)
                                    if (const int k = slots[i * s + j]; k >= 0) val[k] += ev.hessian(i, j);
                              });
  if (terms_ & term_inertia) {
    const double h2 = inertia_->timestep * inertia_->timestep;
    for (int i = 0; i < model_.num_nodes; ++i) {
      val[layout_.diagonal_slots[2 * i]] += model_.mass[i] / h2;
      val[layout_.diagonal_slots[2 * i + 1]] += model_.mass[i] / h2;
    }
  }
  if (exact_pins()) {
    // Decoupled pinned dofs: μ on the diagonal keeps H's scale (its entries are O(μ) in 2D).
    for (int k : layout_.pinned_offdiagonal_slots) val[k] = 0.0;
    const double mu = model_.stiffness_scale();
    for (const Pin& pin : model_.pins)
      for (int d = 0; d < 2; ++d) val[layout_.diagonal_slots[2 * pin.node + d]] = mu;
  }
}

Eigen::MatrixXd Energy::gradient_control_jacobian(const Eigen::VectorXd& x) const {
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(model_.num_dofs(), model_.num_controls());
  if ((terms_ & term_pins) && !exact_pins()) {
    const Eigen::MatrixXd dp = pin_anchors_jacobian(model_, u_);
    for (size_t j = 0; j < model_.pins.size(); ++j)
      D.middleRows<2>(2 * model_.pins[j].node) -= model_.pin_stiffness * dp.middleRows<2>(2 * j);
  }
  if (terms_ & term_actuators)
    for_each_actuator_element(model_, x, u_, false, false, true,
                              [&](size_t a, int, const std::vector<int>& nodes, const ElementEval& ev) {
                                const std::vector<int>& index = model_.controls.actuators[a];
                                for (size_t i = 0; i < nodes.size(); ++i)
                                  for (size_t k = 0; k < index.size(); ++k)
                                    D.block<2, 1>(2 * nodes[i], index[k]) += ev.control_jacobian.block<2, 1>(2 * i, k);
                              });
  if (exact_pins())
    for (const Pin& pin : model_.pins) D.middleRows<2>(2 * pin.node).setZero();
  return D;
}

ForceScale Energy::force_scale(const Eigen::VectorXd& x) const {
  assert(x.size() == model_.num_dofs());
  const bool exact = exact_pins();
  const bool springs = (terms_ & term_pins) && !exact;
  const bool inertia = (terms_ & term_inertia) && inertia_;
  const double h2 = inertia ? inertia_->timestep * inertia_->timestep : 1.0;
  // Forces acting at x, one 2-norm per kind.
  double external = 0.0, inertial = 0.0, pins = 0.0, actuators = 0.0;
  if (terms_ & term_external) external = model_.external_force.norm();
  if (inertia)
    for (int i = 0; i < model_.num_nodes; ++i)
      inertial += (model_.mass[i] / h2 * (node(x, i) - node(inertia_->predicted, i))).squaredNorm();
  if (springs)
    for (size_t j = 0; j < model_.pins.size(); ++j)
      pins += pin_gradient(node(x, model_.pins[j].node), anchors_.segment<2>(2 * j), model_.pin_stiffness).squaredNorm();
  Eigen::VectorXd f_act; // ∇E_act(x; u), every dof (no constraint projection)
  if ((terms_ & term_actuators) && !model_.actuators.empty()) {
    restricted(term_actuators).gradient(x, f_act);
    actuators = f_act.norm();
  }
  if (exact) {
    // The reactions the constraints supply: every other force on the pinned dofs. Only the
    // triangles touching pins contribute elastic force there.
    Eigen::VectorXd f = Eigen::VectorXd::Zero(model_.num_dofs());
    if (terms_ & term_elastic)
      for (int e : model_.pin_triangles) add_triangle_gradient(model_, x, 1.0, e, f);
    if (terms_ & term_external) f -= model_.external_force;
    if (f_act.size()) f += f_act;
    for (const Pin& pin : model_.pins)
      if (model_.node_pin[pin.node] == &pin - model_.pins.data()) pins += node(f, pin.node).squaredNorm();
  }
  ForceScale s;
  s.loads = external + std::sqrt(inertial) + std::sqrt(pins) + actuators;
  // Per-dof stiffness k_i and the round-off of ∇E it implies.
  // With material regions, the stiffest region's 2μ + λ bounds every node's.
  double modulus = 0.0;
  for (int r = 0; r < model_.num_regions(); ++r) {
    const LameParameters lame = model_.region_model(r).small_strain();
    modulus = std::max(modulus, 2.0 * lame.mu + lame.lambda);
  }
  if (!(terms_ & term_elastic)) modulus = 0.0;
  const double ell = model_.element_size;
  Eigen::VectorXd k = modulus * model_.stiffness_weight;
  if (inertia) k += model_.mass / h2;
  if (springs)
    for (const Pin& pin : model_.pins) k[pin.node] += model_.pin_stiffness;
  const double eps4 = 4.0 * std::numeric_limits<double>::epsilon();
  s.roundoff = Eigen::VectorXd::Zero(model_.num_dofs());
  double stiffness2 = 0.0;
  for (int i = 0; i < model_.num_nodes; ++i) {
    if (exact && model_.node_pin[i] >= 0) continue;
    stiffness2 += 2.0 * k[i] * k[i];
    // Both components of a node's elastic force depend on both of its coordinates (and its
    // neighbours', within ℓ) through F⁻ᵀ and J: each dof's floor follows the node's |x| + |y|.
    const double phi = eps4 * k[i] * (std::abs(x[2 * i]) + std::abs(x[2 * i + 1]) + ell);
    s.roundoff[2 * i] = s.roundoff[2 * i + 1] = phi;
  }
  s.stiffness = ell * std::sqrt(stiffness2);
  s.energy = modulus * std::accumulate(model_.area.begin(), model_.area.end(), 0.0) +
             ((terms_ & term_external) ? external * x.norm() : 0.0);
  return s;
}

Eigen::VectorXd energy_densities(const Model& model, const Eigen::VectorXd& x) {
  Eigen::VectorXd psi(model.triangles.size());
  for (size_t e = 0; e < model.triangles.size(); ++e)
    psi[e] =
        element_density(deformation_gradient(gather(x, model.triangles[e]), model.Dm_inv[e]), model.triangle_material(e));
  return psi;
}

} // namespace softmanip
