// The registry of material models (softmanip/material.hpp). A new material is a new file with its
// MaterialModelInfo and one line in kRegistry below. (An explicit table rather than registration
// by static initializers: in a static library the linker drops object files that nothing
// references, and a self-registering material would silently disappear.)

#include "softmanip/material.hpp"

#include "energy/neo_hookean.hpp"
#include "energy/stvk.hpp"

#include <Eigen/LU>
#include <array>

namespace softmanip {

double MaterialModel::out_of_plane_stress(const Eigen::Matrix2d& F) const {
  // σ = P Fᵀ / J in the plane; linear plane strain has ε_zz = 0, so σ_zz = λ tr ε = ν (σ_xx + σ_yy).
  const double J = F.determinant();
  const Eigen::Matrix2d sigma = stress(F) * F.transpose() / J;
  const LameParameters l = small_strain();
  const double nu = l.lambda / (2.0 * (l.lambda + l.mu));
  return nu * sigma.trace();
}

namespace {
const auto& registry() {
  static const std::array kRegistry{
      neo_hookean_material_info(), // the default (Material::model)
      stvk_material_info(),
  };
  return kRegistry;
}
} // namespace

std::span<const MaterialModelInfo> material_models() { return registry(); }

const MaterialModelInfo* find_material_model(const std::string& name) {
  for (const MaterialModelInfo& info : registry())
    if (name == info.name) return &info;
  return nullptr;
}

std::string material_model_names() {
  std::string list;
  for (const MaterialModelInfo& info : registry()) list += (list.empty() ? "" : ", ") + std::string(info.name);
  return list;
}

std::shared_ptr<const MaterialModel> make_material_model(const Material& m) {
  const MaterialModelInfo* info = find_material_model(m.model);
  if (!info)
    throw InputError("/material/model", "unknown material model '" + m.model + "'; expected one of: " +
                                            material_model_names());
  return info->make(m);
}

Material material_from_youngs(const std::string& name, double E, double nu) {
  const MaterialModelInfo* info = find_material_model(name);
  if (!info) throw InputError("/material/model", "unknown material model '" + name + "'");
  // Plane strain (the 2D body is a slice of a long prism).
  return info->from_lame({E / (2.0 * (1.0 + nu)), E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))});
}

} // namespace softmanip
