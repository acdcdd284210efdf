#pragma once

// Internal: the checks every NURBS constructor makes of a control point and
// its weight (curves and surfaces alike).

#include "semform/nurbs/error.h"
#include "semform/nurbs/types.h"

#include <cmath>

namespace semform::nurbs::detail {

/// A finite control point within kMaxCoordinate and a finite positive weight
/// within [kMinWeight, kMaxWeight]; otherwise InputError at the item
/// `pointItem()` or `weightItem()` names (made only on failure).
template <class PointItem, class WeightItem>
void checkControlPoint(const Vec3& p, double w, const PointItem& pointItem, const WeightItem& weightItem) {
  if (!p.allFinite())
    throw InputError(pointItem(), "coordinate is not a finite number");
  if (p.cwiseAbs().maxCoeff() > kMaxCoordinate)
    throw InputError(pointItem(), "coordinate " + formatNumber(p.cwiseAbs().maxCoeff()) +
                                      " is beyond the supported magnitude (1e100): evaluation would overflow");
  if (!std::isfinite(w))
    throw InputError(weightItem(), "weight is not a finite number");
  if (!(w > 0))
    throw InputError(weightItem(), "weight must be positive (got " + formatNumber(w) + ")");
  if (w < kMinWeight || w > kMaxWeight)
    throw InputError(weightItem(), "weight " + formatNumber(w) +
                                       " is outside the supported range 1e-100 to 1e100: evaluation would overflow");
}

} // namespace semform::nurbs::detail
