#include "obsfm/geometry/polygon.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <stdexcept>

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
  return std::abs(SignedArea());
}

Eigen::Vector2d ConvexPolygon::Centroid() const {
  if (vertices.empty()) return Eigen::Vector2d::Zero();
  if (IsEmpty() || Area() <= 0.0) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& v : vertices) mean += v;
    return mean / static_cast<double>(vertices.size());
  }
  BgPoint c(0.0, 0.0);
  bg::centroid(ToBoost(*this), c);
  return {c.x(), c.y()};
}

Box2 ConvexPolygon::Envelope() const {
  Box2 box = Box2::Empty();
  for (const auto& v : vertices) box.Extend(v);
  return box;
}

bool ConvexPolygon::Intersects(const ConvexPolygon& other) const {
  Eigen::Vector2d buffer[kMaxClipVertices];
  return ClipConvex(*this, other, buffer) > 0;
}

ConvexPolygon ConvexPolygon::Intersection(const ConvexPolygon& other) const {
  Eigen::Vector2d buffer[kMaxClipVertices];
  const int count = ClipConvex(*this, other, buffer);
  ConvexPolygon out;
  out.vertices.assign(buffer, buffer + count);
  return out;
}

// Sutherland-Hodgman clipping of `a` by each edge of `b`: exact for convex
// polygons and far cheaper than a general overlay (the pair selection of a
// million images computes about a hundred million of these), with no heap
// allocation.
int ClipConvex(const ConvexPolygon& a, const ConvexPolygon& b,
               Eigen::Vector2d* out) {
  return ClipConvex(a.vertices.data(), static_cast<int>(a.vertices.size()),
                    b.vertices.data(), static_cast<int>(b.vertices.size()),
                    out);
}

int ClipConvex(const Eigen::Vector2d* a, int na, const Eigen::Vector2d* b,
               int nb, Eigen::Vector2d* out) {
  if (na < 3 || nb < 3 || na + nb > kMaxClipVertices / 2) {
    if (na >= 3 && nb >= 3) {
      throw std::invalid_argument(
          "ClipConvex: polygons with too many vertices");
    }
    return 0;
  }
  Box2 box_a = Box2::Empty(), box_b = Box2::Empty();
  for (int k = 0; k < na; ++k) box_a.Extend(a[k]);
  for (int k = 0; k < nb; ++k) box_b.Extend(b[k]);
  if (box_a.max.x() < box_b.min.x() || box_b.max.x() < box_a.min.x() ||
      box_a.max.y() < box_b.min.y() || box_b.max.y() < box_a.min.y()) {
    return 0;
  }
  Eigen::Vector2d scratch[kMaxClipVertices];
  Eigen::Vector2d* current = out;
  Eigen::Vector2d* next = scratch;
  int count = na;
  std::copy(a, a + na, current);
  for (int k = 0; k < nb && count > 0; ++k) {
    const Eigen::Vector2d& p = b[k];
    const Eigen::Vector2d edge = b[k + 1 < nb ? k + 1 : 0] - p;
    // > 0: strictly inside (left of the counter-clockwise edge).
    auto side = [&](const Eigen::Vector2d& q) {
      return edge.x() * (q.y() - p.y()) - edge.y() * (q.x() - p.x());
    };
    int kept = 0;
    // Walk the edges (s -> e) of the current polygon, starting with the
    // closing edge, without a modulo in the loop.
    const Eigen::Vector2d* s = &current[count - 1];
    double ds = side(*s);
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector2d& e = current[i];
      const double de = side(e);
      if ((ds >= 0) != (de >= 0))
        next[kept++] = *s + (e - *s) * (ds / (ds - de));
      if (de >= 0) next[kept++] = e;
      s = &e;
      ds = de;
    }
    std::swap(current, next);
    count = kept;
  }
  if (current != out) std::copy(current, current + count, out);
  // Touching polygons leave a sliver of rounding noise: no overlap.
  double twice_area = 0.0;
  for (int i = 0, j = count - 1; i < count; j = i++) {
    twice_area += out[j].x() * out[i].y() - out[i].x() * out[j].y();
  }
  const double scale =
      std::max(box_a.Width() * box_a.Height(), box_b.Width() * box_b.Height());
  if (count < 3 || 0.5 * twice_area <= 1e-12 * scale) return 0;
  return count;
}

double ConvexPolygon::SignedArea() const {
  double twice = 0.0;
  for (size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector2d& p = vertices[i];
    const Eigen::Vector2d& q = vertices[(i + 1) % vertices.size()];
    twice += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * twice;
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
