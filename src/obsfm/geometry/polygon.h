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
// repeated at the end. The hull comes from Boost.Geometry; overlaps of two
// convex polygons are clipped directly (checked against Boost in the tests).
struct ConvexPolygon {
  std::vector<Eigen::Vector2d> vertices;

  bool IsEmpty() const { return vertices.size() < 3; }
  double Area() const;
  Eigen::Vector2d Centroid() const;  // area centroid
  Box2 Envelope() const;
  double SignedArea() const;  // shoelace; > 0 when counter-clockwise
  // True when the overlap has an area (polygons that only touch do not
  // intersect).
  bool Intersects(const ConvexPolygon& other) const;
  // The (convex) intersection; empty when they do not overlap or only touch.
  ConvexPolygon Intersection(const ConvexPolygon& other) const;
  // Well Known Text (millimetre precision), for CSV output.
  std::string ToWkt() const;
};

// Capacity of the vertex buffers of ClipConvex: a clip of polygons with n
// and m vertices has at most n + m.
inline constexpr int kMaxClipVertices = 256;

// Intersection of two convex polygons written into `out` (room for
// kMaxClipVertices); returns the vertex count, 0 when the overlap has no
// area. Throws std::invalid_argument for polygons of more than 128 vertices
// together.
int ClipConvex(const ConvexPolygon& a, const ConvexPolygon& b,
               Eigen::Vector2d* out);
// The same on raw counter-clockwise vertex arrays.
int ClipConvex(const Eigen::Vector2d* a, int na, const Eigen::Vector2d* b,
               int nb, Eigen::Vector2d* out);

// Convex hull of a point set (Boost.Geometry). Fewer than three distinct,
// non-collinear points give an empty polygon.
ConvexPolygon ConvexHull(const std::vector<Eigen::Vector2d>& points);

}  // namespace obsfm
