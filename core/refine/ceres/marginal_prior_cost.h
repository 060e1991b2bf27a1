// The marginalisation prior (marginalization.h) as a Ceres cost: r = r0 + J (x [-] x0) over
// each keyframe's frame block (pose and exposure, 9), Jacobians in the layout of
// pose_block.h. J is held at the linearisation point x0 (VINS-Mono's factor); d(x [-] x0)/d
// delta is taken as the identity, exact at x0 and to first order in the rotation away from it.
#pragma once

#include <ceres/ceres.h>

#include "core/refine/marginalization.h"

namespace devo {

class MarginalPriorCost final : public ceres::CostFunction {
 public:
  explicit MarginalPriorCost(const MarginalPrior& prior);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const MarginalPrior prior_;
};

}  // namespace devo
