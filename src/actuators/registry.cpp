// The energy actuators of a scene, in the order their controls take in u (controls.hpp): one line
// per kind.

#include "actuators/kinds.hpp"

namespace softmanip {

std::vector<std::shared_ptr<const Actuator>> make_actuators(const Scene& scene) {
  std::vector<std::shared_ptr<const Actuator>> actuators;
  for (size_t k = 0; k < scene.cables.size(); ++k)
    actuators.push_back(make_cable_actuator(scene.cables[k], static_cast<int>(k)));
  for (size_t k = 0; k < scene.cavities.size(); ++k)
    actuators.push_back(make_cavity_actuator(scene.cavities[k], static_cast<int>(k), scene.mesh.rest));
  return actuators;
}

} // namespace softmanip
