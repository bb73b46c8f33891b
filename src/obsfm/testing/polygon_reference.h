#pragma once

#include "obsfm/geometry/polygon.h"

namespace obsfm::reference {

// Boost.Geometry's general overlay: the independent reference for the
// convex clipping of geometry/polygon.h.
bool BoostIntersects(const ConvexPolygon& a, const ConvexPolygon& b);
double BoostIntersectionArea(const ConvexPolygon& a, const ConvexPolygon& b);

}  // namespace obsfm::reference
