#include "obsfm/synthetic/flight_simulator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "obsfm/priors/image_priors.h"

namespace obsfm {
namespace {

TEST(FlightSimulator, PaperPresetsHaveTheImageCountsOfTable1) {
  EXPECT_EQ(SimulateFlight(PaperSitePreset("site1")).NumImages(), 320);
  EXPECT_EQ(SimulateFlight(PaperSitePreset("site2")).NumImages(), 390);
  EXPECT_EQ(SimulateFlight(PaperSitePreset("site3")).NumImages(), 750);
  EXPECT_THROW(PaperSitePreset("site4"), std::invalid_argument);
}

TEST(FlightSimulator, Site3SpacingFromTheNadirFootprint) {
  const SimulatedFlight flight = SimulateFlight(PaperSitePreset("site3"));
  // Nadir NEX-7 at 16 mm, 175 m: 23.4/16*175 m across, 15.6/16*175 m along.
  EXPECT_NEAR(flight.forward_spacing, 0.25 * 15.6 / 16 * 175, 1e-9);
  EXPECT_NEAR(flight.side_spacing, 0.30 * 23.4 / 16 * 175, 1e-9);
  ASSERT_EQ(flight.rig.cameras.size(), 5u);
  EXPECT_DOUBLE_EQ(flight.rig.cameras[1].mount.pitch, 45.0);
  EXPECT_DOUBLE_EQ(flight.rig.cameras[4].mount.roll, 45.0);
  EXPECT_EQ(flight.rig.cameras[0].image_pattern, "*_N.jpg");
  EXPECT_EQ(flight.truth.records[0].image, "site3_000_00000_N.jpg");
  EXPECT_TRUE(flight.truth.geodetic);
}

TEST(FlightSimulator, OverlapsOfTheTrueFootprintsMatchThePlan) {
  FlightPlanOptions plan;
  plan.rig.cameras.resize(1);
  plan.rig.cameras[0].id = std::string("N");
  plan.rig.cameras[0].intrinsics = {600, 400, 500, 300, 200};
  plan.flight_height = 100;
  plan.forward_overlap = 0.8;
  plan.side_overlap = 0.6;
  plan.strips = 3;
  plan.exposures_per_strip = 6;
  plan.strip_heading = 30;
  const SimulatedFlight flight = SimulateFlight(plan);
  const PriorBlock block = BuildPriorBlock(flight.truth, flight.rig, {});
  // Footprint 120 m across x 80 m along: 16 m between shots, 48 m between
  // strips.
  EXPECT_NEAR(flight.forward_spacing, 16.0, 1e-9);
  EXPECT_NEAR(flight.side_spacing, 48.0, 1e-9);
  const auto& f0 = block.images[0].footprint.polygon;
  const double area = f0.Area();
  EXPECT_NEAR(f0.Intersection(block.images[1].footprint.polygon).Area() / area,
              0.8, 1e-6);
  // Strip 2 runs back: its last image sits beside the first of strip 1.
  EXPECT_NEAR(f0.Intersection(block.images[11].footprint.polygon).Area() / area,
              0.6, 1e-6);
  // Serpentine headings.
  EXPECT_DOUBLE_EQ(flight.truth.records[0].angles.x(), 30.0);
  EXPECT_DOUBLE_EQ(flight.truth.records[6].angles.x(), 210.0);
}

TEST(FlightSimulator, NoiseHasTheRequestedSigmaAndIsSeeded) {
  FlightPlanOptions plan = PaperSitePreset("site1");
  plan.origin_lat_lon.reset();
  plan.strips = 20;
  plan.exposures_per_strip = 250;
  plan.sigma_xy = 2.0;
  plan.sigma_z = 3.0;
  plan.sigma_attitude_deg = 0.5;
  const SimulatedFlight a = SimulateFlight(plan);
  const SimulatedFlight b = SimulateFlight(plan);
  double sx = 0, sz = 0, sa = 0;
  const size_t n = a.truth.records.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d =
        a.observed.records[i].position - a.truth.records[i].position;
    sx += d.x() * d.x();
    sz += d.z() * d.z();
    const double dp =
        a.observed.records[i].angles.y() - a.truth.records[i].angles.y();
    sa += dp * dp;
    ASSERT_EQ(a.observed.records[i].position, b.observed.records[i].position);
  }
  EXPECT_NEAR(std::sqrt(sx / n), 2.0, 0.1);
  EXPECT_NEAR(std::sqrt(sz / n), 3.0, 0.15);
  EXPECT_NEAR(std::sqrt(sa / n), 0.5, 0.025);
  EXPECT_DOUBLE_EQ(*a.observed.records[0].sigma_xy, 2.0);
  plan.seed = 99;
  EXPECT_NE(SimulateFlight(plan).observed.records[0].position,
            a.observed.records[0].position);
}

TEST(FlightSimulator, GeodeticOutputMapsBackToThePlannedGrid) {
  FlightPlanOptions plan = PaperSitePreset("site2");
  plan.attitude_wobble_deg = 0;
  const SimulatedFlight flight = SimulateFlight(plan);
  const PriorBlock block = BuildPriorBlock(flight.truth, flight.rig, {});
  // Two cameras per exposure, same position; consecutive exposures one
  // forward spacing apart; flight height above the ground.
  EXPECT_EQ(block.NumExposures(), 195);
  const double step =
      (block.images[2].gnss_position - block.images[0].gnss_position).norm();
  EXPECT_NEAR(step, flight.forward_spacing, 1e-3);
  EXPECT_NEAR(block.images[0].gnss_position.z() - block.ground_z, 120.0, 0.05);
}

}  // namespace
}  // namespace obsfm
