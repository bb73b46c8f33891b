#include "obsfm/geometry/polygon.h"

#include <fmt/format.h>

#include <iterator>
#include <limits>

// Exact double arithmetic: Boost 1.74 otherwise rescales to an integer grid
// and loses about 1e-8 relative precision.
#define BOOST_GEOMETRY_NO_ROBUSTNESS
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>

namespace obsfm {
namespace bg = boost::geometry;
namespace {

using BgPoint = bg::model::d2::point_xy<double>;
// Counter-clockwise, open (last vertex not repeated), like ConvexPolygon.
using BgPolygon = bg::model::polygon<BgPoint, /*ClockWise=*/false,
                                     /*Closed=*/false>;

BgPolygon ToBoost(const ConvexPolygon& polygon) {
  BgPolygon out;
  out.outer().reserve(polygon.vertices.size());
  for (const auto& v : polygon.vertices) {
    out.outer().emplace_back(v.x(), v.y());
  }
  return out;
}

ConvexPolygon FromBoost(const BgPolygon& polygon) {
  ConvexPolygon out;
  out.vertices.reserve(polygon.outer().size());
  for (const auto& p : polygon.outer()) out.vertices.emplace_back(p.x(), p.y());
  return out;
}

}  // namespace

void Box2::Extend(const Eigen::Vector2d& p) {
  min = min.cwiseMin(p);
  max = max.cwiseMax(p);
}

void Box2::Extend(const Box2& other) {
  if (other.IsEmpty()) return;
  Extend(other.min);
  Extend(other.max);
}

Box2 Box2::Empty() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return Box2{{kInf, kInf}, {-kInf, -kInf}};
}

double ConvexPolygon::Area() const {
  if (IsEmpty()) return 0.0;
  return bg::area(ToBoost(*this));
}

Eigen::Vector2d ConvexPolygon::Centroid() const {
  if (vertices.empty()) return Eigen::Vector2d::Zero();
  if (IsEmpty() || Area() <= 0.0) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& v : vertices) mean += v;
    return mean / static_cast<double>(vertices.size());
  }
  BgPoint c;
  bg::centroid(ToBoost(*this), c);
  return {c.x(), c.y()};
}

Box2 ConvexPolygon::Envelope() const {
  Box2 box = Box2::Empty();
  for (const auto& v : vertices) box.Extend(v);
  return box;
}

bool ConvexPolygon::Intersects(const ConvexPolygon& other) const {
  if (IsEmpty() || other.IsEmpty()) return false;
  return bg::intersects(ToBoost(*this), ToBoost(other));
}

ConvexPolygon ConvexPolygon::Intersection(const ConvexPolygon& other) const {
  if (IsEmpty() || other.IsEmpty()) return {};
  std::vector<BgPolygon> pieces;
  bg::intersection(ToBoost(*this), ToBoost(other), pieces);
  // Two convex polygons meet in at most one convex piece.
  if (pieces.empty()) return {};
  ConvexPolygon out = FromBoost(pieces.front());
  if (out.IsEmpty() || out.Area() <= 0.0) return {};
  return out;
}

std::string ConvexPolygon::ToWkt() const {
  if (vertices.empty()) return "POLYGON EMPTY";
  std::string out = "POLYGON((";
  // Closed ring: the first vertex repeated at the end.
  for (size_t i = 0; i <= vertices.size(); ++i) {
    const Eigen::Vector2d& v = vertices[i % vertices.size()];
    fmt::format_to(std::back_inserter(out), "{}{:.3f} {:.3f}", i ? "," : "",
                   v.x(), v.y());
  }
  return out + "))";
}

ConvexPolygon ConvexHull(const std::vector<Eigen::Vector2d>& points) {
  bg::model::multi_point<BgPoint> input;
  for (const auto& p : points) input.emplace_back(p.x(), p.y());
  BgPolygon hull;
  bg::convex_hull(input, hull);
  ConvexPolygon out = FromBoost(hull);
  // Boost returns the hull of a degenerate input as a segment or a point.
  if (out.vertices.size() < 3 || bg::area(hull) <= 0.0) return {};
  return out;
}

}  // namespace obsfm
