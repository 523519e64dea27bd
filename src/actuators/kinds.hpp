#pragma once
// The actuator kinds (one file each) and what the registry needs of them.

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/core/scene.hpp"

namespace softmanip {

std::shared_ptr<const Actuator> make_cable_actuator(const Cable& cable, int index);
std::shared_ptr<const Actuator> make_cavity_actuator(const Cavity& cavity, int index, const Eigen::VectorXd& rest);

} // namespace softmanip
