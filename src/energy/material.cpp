// The registry of material models (softmanip/core/material_info.hpp). A new material is a new file with
// its MaterialModelInfo and one line in SOFTMANIP_MATERIAL_MODELS below. (An explicit table rather than registration
// by static initializers: in a static library the linker drops object files that nothing
// references, and a self-registering material would silently disappear.)

#include "softmanip/energy/material.hpp"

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

// The table: one line per model, the default ("neo-hookean", Material::model) first. X(name)
// stands for the function `const MaterialModelInfo& name_material_info()` that the model's file
// src/energy/<name>.cpp defines (declared and called below from this one list).
#define SOFTMANIP_MATERIAL_MODELS(X) \
  X(neo_hookean)                     \
  X(stvk)                            \
  X(mooney_rivlin)                   \
  /* end of the table */

#define SOFTMANIP_DECLARE_MATERIAL(name) const MaterialModelInfo& name##_material_info();
SOFTMANIP_MATERIAL_MODELS(SOFTMANIP_DECLARE_MATERIAL)
#undef SOFTMANIP_DECLARE_MATERIAL

namespace {
const auto& registry() {
#define SOFTMANIP_MATERIAL_ENTRY(name) name##_material_info(),
  static const std::array kRegistry{SOFTMANIP_MATERIAL_MODELS(SOFTMANIP_MATERIAL_ENTRY)};
#undef SOFTMANIP_MATERIAL_ENTRY
  return kRegistry;
}
} // namespace

std::span<const MaterialModelInfo> material_models() { return registry(); }

std::shared_ptr<const MaterialModel> make_material_model(const Material& m) {
  const MaterialModelInfo* info = find_material_model(m.model);
  if (!info)
    throw InputError("/material/model", "unknown material model '" + m.model + "'; expected one of: " +
                                            material_model_names());
  if (m.values.size() != info->parameters.size())
    throw InputError("/material", "material '" + m.model + "' has " + std::to_string(info->parameters.size()) +
                                      " parameters, got " + std::to_string(m.values.size()) + " values");
  return info->make(m);
}

} // namespace softmanip
