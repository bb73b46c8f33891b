#include "obsfm/sfm/tracks.h"

#include <gtest/gtest.h>

namespace obsfm {
namespace {

VerifiedPair Pair(int64_t a, int64_t b, FeatureMatches matches,
                  TwoViewConfig config = TwoViewConfig::kCalibrated) {
  VerifiedPair p;
  p.image_id1 = a;
  p.image_id2 = b;
  p.config = config;
  p.inlier_matches = std::move(matches);
  return p;
}

TEST(Tracks, ChainsJoinAndConflictsAreDropped) {
  const std::map<int64_t, size_t> features = {{1, 4}, {2, 4}, {3, 4}};
  const std::vector<VerifiedPair> pairs = {
      // 1:0 - 2:1 - 3:2 is one track of three.
      Pair(1, 2, {{0, 1}, {1, 0}, {2, 2}}),
      Pair(2, 3, {{1, 2}, {2, 3}}),
      // 1:2 - 2:2 - 3:3 then 1:3 - 3:3 would give image 1 two features:
      // refused (the weaker pair comes last).
      Pair(1, 3, {{3, 3}}),
      // A watermark pair is not used: 1:1 - 2:0 stays a track of two.
      Pair(1, 3, {{1, 0}}, TwoViewConfig::kWatermark),
  };
  const Tracks tracks = BuildTracks(features, pairs);
  ASSERT_EQ(tracks.tracks.size(), 3u);
  EXPECT_EQ(tracks.refused_matches, 1u);
  const int32_t t = tracks.TrackOf(1, 0);
  ASSERT_GE(t, 0);
  EXPECT_EQ(tracks.tracks[t],
            (std::vector<TrackElement>{{1, 0}, {2, 1}, {3, 2}}));
  EXPECT_EQ(tracks.TrackOf(3, 2), t);
  const int32_t u = tracks.TrackOf(1, 1);
  ASSERT_GE(u, 0);
  EXPECT_EQ(tracks.tracks[u], (std::vector<TrackElement>{{1, 1}, {2, 0}}));
  const int32_t v = tracks.TrackOf(1, 2);
  ASSERT_GE(v, 0);
  EXPECT_EQ(tracks.tracks[v],
            (std::vector<TrackElement>{{1, 2}, {2, 2}, {3, 3}}));
  EXPECT_EQ(tracks.TrackOf(1, 3), -1);  // its match was refused
  EXPECT_EQ(tracks.TrackOf(3, 0), -1);  // only in the watermark pair
}

// Two points seen by four images (features 0 and 1), every pair matched,
// but pair 1-4, the first, has them swapped (two wrong matches). Joined in
// pair order the wrong matches came first, each took one point's track to
// the other's feature of image 4, and the right matches to image 4 were
// refused after them. The right ones close triangles, the wrong ones none:
// joined first, they make the two tracks, and the wrong ones are refused.
TEST(Tracks, MatchesATriangleConfirmsJoinFirst) {
  const std::map<int64_t, size_t> features = {{1, 2}, {2, 2}, {3, 2}, {4, 2}};
  const std::vector<VerifiedPair> pairs = {
      Pair(1, 4, {{0, 1}, {1, 0}}), Pair(1, 2, {{0, 0}, {1, 1}}),
      Pair(1, 3, {{0, 0}, {1, 1}}), Pair(2, 3, {{0, 0}, {1, 1}}),
      Pair(2, 4, {{0, 0}, {1, 1}}), Pair(3, 4, {{0, 0}, {1, 1}}),
  };
  const Tracks tracks = BuildTracks(features, pairs);
  ASSERT_EQ(tracks.tracks.size(), 2u);
  EXPECT_EQ(tracks.refused_matches, 2u);
  for (const uint32_t f : {0u, 1u}) {
    const int32_t t = tracks.TrackOf(1, f);
    ASSERT_GE(t, 0);
    EXPECT_EQ(tracks.tracks[t],
              (std::vector<TrackElement>{{1, f}, {2, f}, {3, f}, {4, f}}));
  }
}

// Features 0 and 1 of images 1 and 2 are one keypoint with two
// orientations: matched orientation to orientation they make two parallel
// tracks of one point; merged, image 3's match to either joins one track.
TEST(Tracks, ColocatedFeaturesAreOneObservation) {
  const std::vector<Eigen::Vector2d> p1 = {{10, 20}, {10, 20}, {50, 60}};
  const std::vector<Eigen::Vector2d> p2 = {{11, 21}, {11, 21}, {51, 61}};
  const std::vector<Eigen::Vector2d> p3 = {{12, 22}, {52, 62}};
  std::vector<VerifiedPair> pairs = {
      Pair(1, 2, {{0, 0}, {1, 1}, {2, 2}}),
      Pair(2, 3, {{1, 0}, {2, 1}}),
      Pair(1, 3, {{0, 0}}),
  };
  const std::map<int64_t, size_t> features = {{1, 3}, {2, 3}, {3, 2}};
  // Unmerged: 1:1 - 2:1 - 3:0 and 1:0 - 2:0, whose join with 3:0 would put
  // two features of image 1 in one track.
  const Tracks parallel = BuildTracks(features, pairs);
  EXPECT_NE(parallel.TrackOf(1, 0), parallel.TrackOf(1, 1));

  const size_t dropped =
      MergeColocatedFeatures({{1, &p1}, {2, &p2}, {3, &p3}}, &pairs);
  EXPECT_EQ(dropped, 1u);  // 1:1 - 2:1 is 1:0 - 2:0 again
  EXPECT_EQ(pairs[0].inlier_matches, (FeatureMatches{{0, 0}, {2, 2}}));
  EXPECT_EQ(pairs[1].inlier_matches, (FeatureMatches{{0, 0}, {2, 1}}));
  const Tracks tracks = BuildTracks(features, pairs);
  EXPECT_EQ(tracks.refused_matches, 0u);
  ASSERT_EQ(tracks.tracks.size(), 2u);
  const int32_t t = tracks.TrackOf(1, 0);
  EXPECT_EQ(tracks.tracks[t],
            (std::vector<TrackElement>{{1, 0}, {2, 0}, {3, 0}}));
  EXPECT_EQ(tracks.TrackOf(1, 1), -1);  // the second orientation: no track
  EXPECT_EQ(tracks.TrackOf(2, 1), -1);
}

}  // namespace
}  // namespace obsfm
