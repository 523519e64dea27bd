#pragma once
/// @file core/material_info.hpp
/// What a scene may say about a material, without the densities: the registered models by name,
/// each with its declared parameters (JSON key, unit, bounds, default, description) and its
/// small-strain relation to the Lamé constants / (E, ν). The scene's parser, validation, the
/// Python properties, the viewer's sliders and the docs read this table; the densities themselves
/// (softmanip/energy/material.hpp, src/energy/) are reached only through `MaterialModelInfo::make`.
///
/// Layering: the core (scene parsing, validation, the Model) includes this header only; the energy
/// implements the densities behind it. The table itself is src/energy/material.cpp, one line per model.

#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace softmanip {

class MaterialModel; // softmanip/energy/material.hpp
struct MaterialModelInfo;

/// Small-strain (linearized at F = I) Lamé constants: P ≈ 2μ ε + λ tr(ε) I.
struct LameParameters {
  double mu = 0.0;
  double lambda = 0.0;
};

/// Plane-strain Lamé constants of Young's modulus E and Poisson ratio ν:
/// μ = E / (2(1+ν)), λ = E ν / ((1+ν)(1−2ν)).
LameParameters lame_from_youngs(double E, double nu);

/// One declared parameter of a material model. Valid values lie in (min, max), or [min, max) when
/// min_inclusive, and are finite.
struct MaterialParameter {
  const char* name;        ///< the JSON key of "material", e.g. "mu"
  const char* unit;        ///< e.g. "energy/area"
  double min;              ///< lower bound
  bool min_inclusive;      ///< whether min itself is allowed (false: > min)
  double default_value;    ///< used when the scene omits the key
  const char* description; ///< one line, for messages, docs, Python and the viewer
  double max = std::numeric_limits<double>::infinity(); ///< upper bound (exclusive)
  /// "> 0", ">= 0": the bounds as text, for messages and docs.
  std::string bounds_text() const;
  /// Whether v is finite and within the bounds.
  bool accepts(double v) const;
};

/// A material: a registered model name and its parameter values, in the order of the model's
/// `MaterialModelInfo::parameters`. Plain data; `make_material_model` (softmanip/energy/material.hpp)
/// turns it into a density.
struct Material {
  std::string model = "neo-hookean";        ///< registered model name (material_models())
  std::vector<double> values{1024.0, 1024.0}; ///< neo-Hookean μ = κ = 1024 [energy / area]

  /// A neo-Hookean or St. Venant–Kirchhoff material (parameters μ, κ: κ is Lamé's λ at small strain).
  static Material neo_hookean(double mu, double kappa) { return {"neo-hookean", {mu, kappa}}; }
  static Material stvk(double mu, double kappa) { return {"stvk", {mu, kappa}}; }
  /// Model `model` (registered) with every parameter at its declared default.
  static Material defaults(const std::string& model);

  /// This material switched to model `model` (registered): each of its parameters keeps the value
  /// of the parameter of the same name here (μ, κ from neo-Hookean to StVK), else its default.
  Material with_model(const std::string& model) const;

  /// The registry entry of `model`, or nullptr if unregistered.
  const MaterialModelInfo* info() const;
  /// The index of parameter `name` in `values`, or −1 (unknown name or model).
  int index(std::string_view name) const;
  /// The value of parameter `name`; throws std::out_of_range if the model has no such parameter.
  double value(std::string_view name) const;
  /// Sets parameter `name`; throws std::out_of_range if the model has no such parameter.
  void set(std::string_view name, double v);
  /// μ and κ of the models that have them (neo-hookean, stvk, and κ of mooney-rivlin).
  double mu() const { return value("mu"); }
  double kappa() const { return value("kappa"); }
  /// The Lamé constants of the linearization at F = I (info()->small_strain).
  LameParameters small_strain() const;
  /// The small-strain shear modulus: the scale of the elastic forces (Newton's tolerances, the
  /// exact pins' diagonal, the IK regularizer, the colour ranges).
  double stiffness_scale() const { return small_strain().mu; }

  bool operator==(const Material&) const = default;
};

/// One registry entry: everything about a model but its density's formulas.
struct MaterialModelInfo {
  const char* name;        ///< the scene's "material": {"model": name}
  const char* description; ///< one line, for docs and the viewer
  std::span<const MaterialParameter> parameters; ///< in the order of Material::values
  /// The Lamé constants of the linearization at F = I, of the values (in parameter order).
  LameParameters (*small_strain)(std::span<const double> values);
  /// Values whose small_strain is `lame` (used for "youngs_modulus"/"poisson_ratio"); the inverse
  /// of small_strain (one of them, for a model with more than two parameters).
  std::vector<double> (*from_lame)(const LameParameters& lame);
  /// The density with the values of `m` (m.model is not looked at); implemented in src/energy.
  std::shared_ptr<const MaterialModel> (*make)(const Material& m);

  /// The index of parameter `name`, or −1.
  int index(std::string_view name) const;
  /// A material of this model with the given values (checked against the count only).
  Material material(std::vector<double> values) const;
};

/// The registered models, the default ("neo-hookean") first.
std::span<const MaterialModelInfo> material_models();
/// The entry named `name`, or nullptr.
const MaterialModelInfo* find_material_model(std::string_view name);
/// "neo-hookean, stvk": the registered names, for messages.
std::string material_model_names();

/// Model `name` (which must be registered) with small-strain Young's modulus E and Poisson
/// ratio ν in plane strain (lame_from_youngs, then the model's from_lame).
Material material_from_youngs(const std::string& name, double E, double nu);

/// Throws InputError at `path` + "/model" for an unregistered model, at `path` + "/values" for a
/// wrong count, and at `path` + "/<name>" for a value outside its declared bounds.
void validate_material(const Material& m, const std::string& path);

} // namespace softmanip
