#pragma once

// Internal: a semform NURBS surface as Open CASCADE's Geom_BSplineSurface
// (poles, weights, distinct knots with multiplicities, as given). Used by
// the STEP plugin and by the benchmarks that hand the same surfaces to OCCT;
// includes OCCT's headers, so only code that links OCCT includes it.

#include "semform/nurbs/surface.h"

#include <Geom_BSplineSurface.hxx>
#include <Standard_Handle.hxx>
#include <TColStd_Array1OfInteger.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <TColStd_Array2OfReal.hxx>
#include <TColgp_Array2OfPnt.hxx>
#include <gp_Pnt.hxx>
#include <vector>

namespace semform::io::detail {

/// Distinct knots and their multiplicities, as OCCT takes them.
inline void knotsOf(const nurbs::KnotVector& kv, TColStd_Array1OfReal& knots, TColStd_Array1OfInteger& mults) {
  std::vector<double> values;
  std::vector<int> counts;
  for (double u : kv.knots()) {
    if (!values.empty() && u == values.back())
      ++counts.back();
    else {
      values.push_back(u);
      counts.push_back(1);
    }
  }
  knots.Resize(1, static_cast<int>(values.size()), false);
  mults.Resize(1, static_cast<int>(values.size()), false);
  for (std::size_t i = 0; i < values.size(); ++i) {
    knots.SetValue(static_cast<int>(i) + 1, values[i]);
    mults.SetValue(static_cast<int>(i) + 1, counts[i]);
  }
}

inline Handle(Geom_BSplineSurface) toOcct(const nurbs::NurbsSurface& s) {
  const int nu = static_cast<int>(s.countU()), nv = static_cast<int>(s.countV());
  TColgp_Array2OfPnt poles(1, nu, 1, nv);
  TColStd_Array2OfReal weights(1, nu, 1, nv);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const nurbs::Vec3 p = s.controlPoint(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
      poles.SetValue(i + 1, j + 1, gp_Pnt(p.x(), p.y(), p.z()));
      weights.SetValue(i + 1, j + 1, s.weight(static_cast<std::size_t>(i), static_cast<std::size_t>(j)));
    }
  TColStd_Array1OfReal uk(1, 1), vk(1, 1);
  TColStd_Array1OfInteger um(1, 1), vm(1, 1);
  knotsOf(s.knotsU(), uk, um);
  knotsOf(s.knotsV(), vk, vm);
  if (s.isRational())
    return new Geom_BSplineSurface(poles, weights, uk, vk, um, vm, s.degreeU(), s.degreeV());
  return new Geom_BSplineSurface(poles, uk, vk, um, vm, s.degreeU(), s.degreeV());
}

} // namespace semform::io::detail
