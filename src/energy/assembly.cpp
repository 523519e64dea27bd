// Layer 3 of the energy: local-to-global assembly of every term into one value, one gradient vector
// and the values of one fixed-pattern CSC Hessian (slots precomputed by make_hessian_layout).

#include "softmanip/energy.hpp"

#include "energy/neo_hookean.hpp"
#include "energy/pins.hpp"
#include "energy/triangle.hpp"

#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>

namespace softmanip {

const char* term_name(EnergyTerm t) {
  switch (t) {
  case term_elastic: return "elastic";
  case term_pins: return "pins";
  case term_external: return "external";
  case term_inertia: return "inertia";
  default: return "total";
  }
}

namespace {
Vector6d gather(const Eigen::VectorXd& x, const std::array<int, 3>& t) {
  Vector6d q;
  q << node(x, t[0]), node(x, t[1]), node(x, t[2]);
  return q;
}
} // namespace

double elastic_energy(const Model& model, const Eigen::VectorXd& x) {
  double E = 0.0;
  for (size_t e = 0; e < model.triangles.size(); ++e) {
    const double Ee = triangle_energy(gather(x, model.triangles[e]), model.Dm_inv[e], model.area[e], model.material);
    if (!std::isfinite(Ee)) return std::numeric_limits<double>::infinity();
    E += Ee;
  }
  return E;
}

void add_elastic_gradient(const Model& model, const Eigen::VectorXd& x, double scale, Eigen::VectorXd& g) {
  for (size_t e = 0; e < model.triangles.size(); ++e) {
    const auto& t = model.triangles[e];
    const Vector6d ge = triangle_gradient(gather(x, t), model.Dm_inv[e], model.area[e], model.material);
    for (int a = 0; a < 3; ++a) g.segment<2>(2 * t[a]) += scale * ge.segment<2>(2 * a);
  }
}

Energy::Energy(const Model& model, const HessianLayout& layout, Eigen::VectorXd anchors, const Inertia* inertia,
               unsigned terms)
    : model_(model), layout_(layout), anchors_(std::move(anchors)), inertia_(inertia), terms_(terms) {
  assert(anchors_.size() == 2 * static_cast<Eigen::Index>(model.pins.size()));
  if (!inertia_) terms_ &= ~unsigned(term_inertia);
}

double Energy::value(const Eigen::VectorXd& x) const {
  assert(x.size() == model_.num_dofs());
  double E = 0.0;
  if (terms_ & term_elastic) {
    E = elastic_energy(model_, x);
    if (!std::isfinite(E)) return E;
  }
  if (terms_ & term_pins)
    for (size_t j = 0; j < model_.pins.size(); ++j)
      E += pin_energy(node(x, model_.pins[j].node), anchors_.segment<2>(2 * j), model_.pin_stiffness);
  if (terms_ & term_external) E -= model_.external_force.dot(x);
  if (terms_ & term_inertia) {
    const double h2 = inertia_->timestep * inertia_->timestep;
    for (int i = 0; i < model_.num_nodes; ++i)
      E += 0.5 * model_.mass[i] / h2 * (node(x, i) - node(inertia_->predicted, i)).squaredNorm();
  }
  return E;
}

void Energy::gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
  g.setZero(model_.num_dofs());
  if (terms_ & term_elastic) add_elastic_gradient(model_, x, 1.0, g);
  if (terms_ & term_pins)
    for (size_t j = 0; j < model_.pins.size(); ++j) {
      const int i = model_.pins[j].node;
      g.segment<2>(2 * i) += pin_gradient(node(x, i), anchors_.segment<2>(2 * j), model_.pin_stiffness);
    }
  if (terms_ & term_external) g -= model_.external_force;
  if (terms_ & term_inertia) {
    const double h2 = inertia_->timestep * inertia_->timestep;
    for (int i = 0; i < model_.num_nodes; ++i)
      g.segment<2>(2 * i) += model_.mass[i] / h2 * (node(x, i) - node(inertia_->predicted, i));
  }
}

void Energy::hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>& H, bool project) const {
  assert(H.nonZeros() == layout_.matrix.nonZeros() && H.isCompressed());
  double* val = H.valuePtr();
  std::fill(val, val + H.nonZeros(), 0.0);
  if (terms_ & term_elastic) {
    for (size_t e = 0; e < model_.triangles.size(); ++e) {
      const Matrix6d He =
          triangle_hessian(gather(x, model_.triangles[e]), model_.Dm_inv[e], model_.area[e], model_.material, project);
      const auto& slots = layout_.triangle_slots[e];
      int k = 0;
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b <= a; ++b) val[slots[k++]] += He(a, b);
    }
  }
  if (terms_ & term_pins)
    for (const Pin& pin : model_.pins) {
      val[layout_.diagonal_slots[2 * pin.node]] += model_.pin_stiffness;
      val[layout_.diagonal_slots[2 * pin.node + 1]] += model_.pin_stiffness;
    }
  if (terms_ & term_inertia) {
    const double h2 = inertia_->timestep * inertia_->timestep;
    for (int i = 0; i < model_.num_nodes; ++i) {
      val[layout_.diagonal_slots[2 * i]] += model_.mass[i] / h2;
      val[layout_.diagonal_slots[2 * i + 1]] += model_.mass[i] / h2;
    }
  }
}

double Energy::force_scale() const {
  const double total_area = std::accumulate(model_.area.begin(), model_.area.end(), 0.0);
  return model_.external_force.norm() + model_.material.mu * std::sqrt(total_area);
}

Eigen::VectorXd energy_densities(const Model& model, const Eigen::VectorXd& x) {
  Eigen::VectorXd psi(model.triangles.size());
  for (size_t e = 0; e < model.triangles.size(); ++e)
    psi[e] = psi_neohookean(deformation_gradient(gather(x, model.triangles[e]), model.Dm_inv[e]), model.material);
  return psi;
}

} // namespace softmanip
