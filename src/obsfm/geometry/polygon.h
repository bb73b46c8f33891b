#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace obsfm {

// Axis-aligned box in the ground plane.
struct Box2 {
  Eigen::Vector2d min{0, 0};
  Eigen::Vector2d max{0, 0};
  double Width() const { return max.x() - min.x(); }
  double Height() const { return max.y() - min.y(); }
  void Extend(const Eigen::Vector2d& p);
  void Extend(const Box2& other);
  static Box2 Empty();
  bool IsEmpty() const { return min.x() > max.x(); }
};

// A convex polygon in the ground plane, vertices counter-clockwise, not
// repeated at the end. Geometry is done by Boost.Geometry.
struct ConvexPolygon {
  std::vector<Eigen::Vector2d> vertices;

  bool IsEmpty() const { return vertices.size() < 3; }
  double Area() const;
  Eigen::Vector2d Centroid() const;  // area centroid
  Box2 Envelope() const;
  bool Intersects(const ConvexPolygon& other) const;
  // The (convex) intersection; empty when they do not overlap or only touch.
  ConvexPolygon Intersection(const ConvexPolygon& other) const;
  // Well Known Text (millimetre precision), for CSV output.
  std::string ToWkt() const;
};

// Convex hull of a point set (Boost.Geometry). Fewer than three distinct,
// non-collinear points give an empty polygon.
ConvexPolygon ConvexHull(const std::vector<Eigen::Vector2d>& points);

}  // namespace obsfm
