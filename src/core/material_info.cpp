// The parts of the material registry that need no density (softmanip/core/material_info.hpp): lookup by
// name, parameter access and validation. The table itself, which also holds each model's `make`,
// is material_models() in src/energy/material.cpp.

#include "softmanip/core/material_info.hpp"
#include "softmanip/core/scene.hpp"

#include <cmath>
#include <charconv>
#include <stdexcept>

namespace softmanip {

LameParameters lame_from_youngs(double E, double nu) {
  return {E / (2.0 * (1.0 + nu)), E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))};
}

namespace {
/// Shortest text that reads back to v (as validate_scene's messages).
std::string number(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}
} // namespace

std::string MaterialParameter::bounds_text() const {
  std::string s = (min_inclusive ? ">= " : "> ") + number(min);
  if (std::isfinite(max)) s += " and < " + number(max);
  return s;
}

bool MaterialParameter::accepts(double v) const {
  return std::isfinite(v) && (min_inclusive ? v >= min : v > min) && v < max;
}

int MaterialModelInfo::index(std::string_view n) const {
  for (std::size_t i = 0; i < parameters.size(); ++i)
    if (n == parameters[i].name) return static_cast<int>(i);
  return -1;
}

Material MaterialModelInfo::material(std::vector<double> values) const {
  if (values.size() != parameters.size())
    throw std::invalid_argument(std::string("material '") + name + "' has " + std::to_string(parameters.size()) +
                                " parameters, got " + std::to_string(values.size()) + " values");
  return Material{name, std::move(values)};
}

Material Material::defaults(const std::string& model) {
  const MaterialModelInfo* info = find_material_model(model);
  if (!info) throw std::invalid_argument("unknown material model '" + model + "'");
  Material m{model, {}};
  for (const MaterialParameter& p : info->parameters) m.values.push_back(p.default_value);
  return m;
}

Material Material::with_model(const std::string& name) const {
  Material m = defaults(name);
  const MaterialModelInfo& to = *m.info();
  for (std::size_t i = 0; i < to.parameters.size(); ++i)
    if (const int k = index(to.parameters[i].name); k >= 0) m.values[i] = values[static_cast<std::size_t>(k)];
  return m;
}

const MaterialModelInfo* Material::info() const { return find_material_model(model); }

int Material::index(std::string_view name) const {
  const MaterialModelInfo* i = info();
  const int k = i ? i->index(name) : -1;
  return k >= 0 && static_cast<std::size_t>(k) < values.size() ? k : -1;
}

double Material::value(std::string_view name) const {
  const int k = index(name);
  if (k < 0) throw std::out_of_range("material '" + model + "' has no parameter '" + std::string(name) + "'");
  return values[static_cast<std::size_t>(k)];
}

void Material::set(std::string_view name, double v) {
  const int k = index(name);
  if (k < 0) throw std::out_of_range("material '" + model + "' has no parameter '" + std::string(name) + "'");
  values[static_cast<std::size_t>(k)] = v;
}

LameParameters Material::small_strain() const {
  const MaterialModelInfo* i = info();
  if (!i) throw std::invalid_argument("unknown material model '" + model + "'");
  return i->small_strain(values);
}

const MaterialModelInfo* find_material_model(std::string_view name) {
  for (const MaterialModelInfo& info : material_models())
    if (name == info.name) return &info;
  return nullptr;
}

std::string material_model_names() {
  std::string list;
  for (const MaterialModelInfo& info : material_models()) list += (list.empty() ? "" : ", ") + std::string(info.name);
  return list;
}

Material material_from_youngs(const std::string& name, double E, double nu) {
  const MaterialModelInfo* info = find_material_model(name);
  if (!info) throw InputError("/material/model", "unknown material model '" + name + "'");
  return Material{name, info->from_lame(lame_from_youngs(E, nu))}; // plane strain: a slice of a long prism
}

void validate_material(const Material& m, const std::string& path) {
  const MaterialModelInfo* info = m.info();
  if (!info)
    throw InputError(path + "/model",
                     "unknown material model '" + m.model + "'; expected one of: " + material_model_names());
  if (m.values.size() != info->parameters.size())
    throw InputError(path, "material '" + m.model + "' has " + std::to_string(info->parameters.size()) +
                               " parameters, got " + std::to_string(m.values.size()) + " values");
  for (std::size_t i = 0; i < m.values.size(); ++i) {
    const MaterialParameter& p = info->parameters[i];
    if (p.accepts(m.values[i])) continue;
    const bool positive = p.min == 0.0 && !p.min_inclusive && !std::isfinite(p.max);
    throw InputError(path + "/" + p.name, (positive ? std::string("must be a positive finite number")
                                                    : "must be finite and " + p.bounds_text()) +
                                              ", got " + number(m.values[i]));
  }
}

} // namespace softmanip
