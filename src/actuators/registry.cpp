// The table of actuator kinds (actuator.hpp). A new kind is a new file with its plain data and
// ActuatorKind, and one line in kTable below; its position fixes where its controls go in u and
// where scene_to_json writes its key. (An explicit table rather than registration by static
// initializers: in a static library the linker drops object files that nothing references, and a
// self-registering kind would silently disappear.)

#include "actuators/kinds.hpp"
#include "softmanip/actuators/force.hpp"

#include <array>

namespace softmanip {

namespace {
const auto& table() {
  static const std::array kTable{
      &Cable::actuator_kind(),
      &Cavity::actuator_kind(),
      &Force::actuator_kind(),
  };
  return kTable;
}
} // namespace

std::span<const ActuatorKind* const> actuator_kinds() { return table(); }

const ActuatorKind* find_actuator_kind(const std::string& name) {
  for (const ActuatorKind* kind : table())
    if (name == kind->name) return kind;
  return nullptr;
}

int actuator_kind_index(const ActuatorKind& kind) {
  for (size_t k = 0; k < table().size(); ++k)
    if (table()[k] == &kind) return static_cast<int>(k);
  return static_cast<int>(table().size()); // not registered: after every registered kind
}

const char* Actuator::kind() const { return kind_info().name; }
bool Actuator::closed() const { return kind_info().style.closed; }

std::vector<std::shared_ptr<const Actuator>> make_actuators(const Scene& scene) {
  std::vector<std::shared_ptr<const Actuator>> actuators;
  std::vector<int> per_kind(table().size() + 1, 0);
  for (const ActuatorSpec& spec : scene.actuators) {
    const ActuatorKind& kind = *spec.kind();
    actuators.push_back(kind.make(spec, per_kind[static_cast<size_t>(actuator_kind_index(kind))]++, scene));
  }
  return actuators;
}

} // namespace softmanip
