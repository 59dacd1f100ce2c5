#include "geometry/canonical.h"

#include "common/error.h"

namespace pm::geo {

CanonicalFrame CanonicalFrame::of(const MatX3d& V) {
  if (V.rows() < 2 || !V.allFinite()) throw InputError("canonical frame: need at least two finite vertices");
  CanonicalFrame frame;
  frame.center = V.colwise().mean();
  const double radius = (V.rowwise() - frame.center).rowwise().norm().maxCoeff();
  if (!(radius > 0)) throw InputError("canonical frame: all vertices coincide");
  frame.scale = 1.0 / radius;
  return frame;
}

}  // namespace pm::geo
