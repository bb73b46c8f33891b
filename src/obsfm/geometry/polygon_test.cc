#include "obsfm/geometry/polygon.h"

#include <gtest/gtest.h>

#include <random>

#include "obsfm/testing/polygon_reference.h"

namespace obsfm {
namespace {

ConvexPolygon Square(double x, double y, double size) {
  return ConvexHull(
      {{x, y}, {x + size, y}, {x + size, y + size}, {x, y + size}});
}

TEST(ConvexPolygon, HullDropsInteriorPointsAndIsCounterClockwise) {
  const ConvexPolygon hull =
      ConvexHull({{0, 0}, {2, 0}, {1, 1}, {2, 2}, {0, 2}, {0.5, 1.5}});
  ASSERT_EQ(hull.vertices.size(), 4u);
  EXPECT_DOUBLE_EQ(hull.Area(), 4.0);  // positive: counter-clockwise
  EXPECT_TRUE(hull.Centroid().isApprox(Eigen::Vector2d(1, 1)));
}

TEST(ConvexPolygon, DegenerateHullIsEmpty) {
  EXPECT_TRUE(ConvexHull({{0, 0}, {1, 1}, {2, 2}}).IsEmpty());
  EXPECT_TRUE(ConvexHull({{3, 3}, {3, 3}, {3, 3}}).IsEmpty());
  EXPECT_TRUE(ConvexHull({}).IsEmpty());
}

TEST(ConvexPolygon, TriangleCentroid) {
  const ConvexPolygon tri = ConvexHull({{0, 0}, {3, 0}, {0, 6}});
  EXPECT_DOUBLE_EQ(tri.Area(), 9.0);
  EXPECT_TRUE(tri.Centroid().isApprox(Eigen::Vector2d(1, 2)));
}

TEST(ConvexPolygon, IntersectionOfOverlappingSquares) {
  const ConvexPolygon a = Square(0, 0, 1), b = Square(0.5, 0.25, 1);
  EXPECT_TRUE(a.Intersects(b));
  const ConvexPolygon c = a.Intersection(b);
  EXPECT_NEAR(c.Area(), 0.5 * 0.75, 1e-12);
  const Box2 box = c.Envelope();
  EXPECT_NEAR(box.Width(), 0.5, 1e-12);
  EXPECT_NEAR(box.Height(), 0.75, 1e-12);
}

TEST(ConvexPolygon, DisjointAndTouching) {
  const ConvexPolygon a = Square(0, 0, 1);
  EXPECT_FALSE(a.Intersects(Square(2, 0, 1)));
  EXPECT_TRUE(a.Intersection(Square(2, 0, 1)).IsEmpty());
  // Sharing an edge or a corner: the overlap has no area.
  EXPECT_FALSE(a.Intersects(Square(1, 0, 1)));
  EXPECT_TRUE(a.Intersection(Square(1, 0, 1)).IsEmpty());
  EXPECT_FALSE(a.Intersects(Square(1, 1, 1)));
  // One inside the other.
  EXPECT_NEAR(a.Intersection(Square(0.25, 0.25, 0.5)).Area(), 0.25, 1e-15);
  EXPECT_NEAR(Square(0.25, 0.25, 0.5).Intersection(a).Area(), 0.25, 1e-15);
}

}  // namespace
}  // namespace obsfm

namespace obsfm {
namespace {

TEST(ConvexPolygon, ClippingAgreesWithBoostOnRandomPolygons) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> coord(-10, 10);
  std::uniform_int_distribution<int> count(3, 12);
  int overlapping = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    auto random_hull = [&](double dx) {
      std::vector<Eigen::Vector2d> points(count(rng));
      for (auto& p : points)
        p = Eigen::Vector2d(coord(rng) * 0.5 + dx, coord(rng) * 0.5);
      return ConvexHull(points);
    };
    const ConvexPolygon a = random_hull(0), b = random_hull(coord(rng) * 0.6);
    if (a.IsEmpty() || b.IsEmpty()) continue;
    const double expected = reference::BoostIntersectionArea(a, b);
    const ConvexPolygon c = a.Intersection(b);
    EXPECT_NEAR(c.Area(), expected, 1e-9 * (1 + expected));
    EXPECT_EQ(a.Intersects(b), expected > 1e-9) << trial;
    if (!c.IsEmpty()) {
      ++overlapping;
      EXPECT_GT(c.SignedArea(), 0.0);  // counter-clockwise
    }
  }
  EXPECT_GT(overlapping, 500);
}

TEST(ConvexPolygon, WktIsAClosedRing) {
  EXPECT_EQ(
      Square(0, 0, 1).ToWkt(),
      "POLYGON((0.000 0.000,1.000 0.000,1.000 1.000,0.000 1.000,0.000 0.000))");
  EXPECT_EQ(ConvexPolygon().ToWkt(), "POLYGON EMPTY");
}

}  // namespace
}  // namespace obsfm
