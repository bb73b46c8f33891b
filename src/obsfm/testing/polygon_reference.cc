#include "obsfm/testing/polygon_reference.h"

// Exact double arithmetic, as in geometry/polygon.cc.
#define BOOST_GEOMETRY_NO_ROBUSTNESS
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>

namespace obsfm::reference {
namespace {

namespace bg = boost::geometry;
using BgPoint = bg::model::d2::point_xy<double>;
using BgPolygon = bg::model::polygon<BgPoint, /*ClockWise=*/false,
                                     /*Closed=*/false>;

BgPolygon ToBoost(const ConvexPolygon& polygon) {
  BgPolygon out;
  for (const auto& v : polygon.vertices) out.outer().emplace_back(v.x(), v.y());
  return out;
}

}  // namespace

bool BoostIntersects(const ConvexPolygon& a, const ConvexPolygon& b) {
  return bg::intersects(ToBoost(a), ToBoost(b));
}

double BoostIntersectionArea(const ConvexPolygon& a, const ConvexPolygon& b) {
  std::vector<BgPolygon> pieces;
  bg::intersection(ToBoost(a), ToBoost(b), pieces);
  double area = 0.0;
  for (const auto& piece : pieces) area += bg::area(piece);
  return area;
}

}  // namespace obsfm::reference
