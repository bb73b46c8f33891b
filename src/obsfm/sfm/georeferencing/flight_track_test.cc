#include "obsfm/sfm/georeferencing/flight_track.h"

#include <gtest/gtest.h>

namespace obsfm {

namespace {

// One rolling-shutter camera (30 ms) flown east at 12 m/s, an exposure every
// 2 s (24 m), then a 10 s turn and back west; image 4 has no capture time,
// image 9 no GNSS prior, and a global-shutter camera shoots with image 1.
Reconstruction Flight() {
  Reconstruction rec;
  rec.cameras[1].camera_id = 1;
  rec.cameras[1].readout_s = 0.030;
  rec.cameras[2].camera_id = 2;
  auto add = [&](int64_t id, int64_t camera, std::optional<double> t,
                 std::optional<Eigen::Vector3d> center) {
    SfmImage& image = rec.images[id];
    image.image_id = id;
    image.name = "i" + std::to_string(id);
    image.camera_id = camera;
    image.capture_time_s = t;
    image.prior_center = center;
  };
  for (int i = 0; i < 3; ++i)
    add(i + 1, 1, 100.0 + 2 * i, Eigen::Vector3d(24.0 * i, 0, 80));
  add(4, 1, std::nullopt, Eigen::Vector3d(72, 0, 80));
  for (int i = 0; i < 3; ++i)
    add(5 + i, 1, 114.0 + 2 * i, Eigen::Vector3d(48 - 24.0 * i, 30, 80));
  add(9, 1, 120.0, std::nullopt);
  add(10, 2, 100.0, Eigen::Vector3d(0, 0, 80));
  return rec;
}

TEST(FlightTrack, VelocitiesFromTheTrackNotAcrossATurn) {
  Reconstruction rec = Flight();
  EXPECT_EQ(SetTrackVelocities({}, &rec), 7u);
  // Image 1's next exposure is image 2 (image 10 is the same exposure):
  // one-sided, 12 m/s east.
  const Eigen::Vector3d east(12, 0, 0);
  EXPECT_LT((*rec.images.at(1).track_velocity - east).norm(), 1e-9);
  EXPECT_LT((*rec.images.at(2).track_velocity - east).norm(), 1e-9);
  // Image 3 is last on its strip (the turn takes 10 s > 3 s).
  EXPECT_LT((*rec.images.at(3).track_velocity - east).norm(), 1e-9);
  EXPECT_FALSE(rec.images.at(4).track_velocity);
  EXPECT_LT((*rec.images.at(6).track_velocity + east).norm(), 1e-9);
  EXPECT_FALSE(rec.images.at(9).track_velocity);
  // Image 10 shares image 1's exposure, and its velocity.
  EXPECT_LT((*rec.images.at(10).track_velocity - east).norm(), 1e-9);
}

TEST(FlightTrack, ShortestIntervalOfEachRollingShutterCamera) {
  const Reconstruction rec = Flight();
  const std::vector<CaptureInterval> intervals =
      ShortestCaptureIntervals({}, rec);
  ASSERT_EQ(intervals.size(), 1u);  // camera 2 reads out at once
  EXPECT_EQ(intervals[0].camera_id, 1);
  EXPECT_DOUBLE_EQ(intervals[0].interval_s, 2.0);
  EXPECT_EQ(intervals[0].image1, "i1");
  EXPECT_EQ(intervals[0].image2, "i2");
}

TEST(FlightTrack, OptionsAreChecked) {
  FlightTrackOptions bad;
  bad.max_gap_s = 0.01;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace obsfm
