#pragma once
// The regularizer's continuation (RegularizerSettings): the stages' weights and stationarity
// thresholds, shared by the batch optimizers (optimizers.cpp) and live manipulation (live_ik.cpp).

#include "softmanip/ik/ik_settings.hpp"

namespace softmanip {

/// The last stage: no regularizer in force at `weight`, or no continuation.
inline bool final_stage(const IkSettings& s, double weight) {
  return weight == 0.0 || !s.regularizer.continuation;
}

/// Relative decrease below which a stage counts as stationary: loose while the regularizer only
/// steers (its minimizer is not the answer), tight in the last stage.
inline double stationary_decrease(const IkSettings& s, double weight) {
  return final_stage(s, weight) ? 1e-10 : 1e-5;
}

/// The weight of stage `stage` (≥ 1) after a stage at `weight`: × continuation_factor for
/// continuation_stages stages, then 0.
inline double next_stage_weight(const IkSettings& s, int stage, double weight) {
  return stage > s.regularizer.continuation_stages ? 0.0 : weight * s.regularizer.continuation_factor;
}

} // namespace softmanip
