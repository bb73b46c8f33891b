#include "obsfm/sfm/incremental/incremental_mapper.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include "obsfm/sfm/estimators/absolute_pose.h"
#include "obsfm/sfm/estimators/relative_pose.h"
#include "obsfm/util/median.h"
#include "obsfm/util/timer.h"

namespace obsfm {

void IncrementalMapperOptions::Check() const {
  if (init_min_num_inliers < 8 || abs_pose_min_num_inliers < 4) {
    throw std::invalid_argument(
        "init_min_num_inliers must be >= 8 and abs_pose_min_num_inliers >= 4");
  }
  if (!(init_min_tri_angle_deg > 0) || !(abs_pose_max_error_px > 0) ||
      !(filter_max_error_px > 0)) {
    throw std::invalid_argument("mapper angles and errors must be > 0");
  }
  if (!(filter_min_tri_angle_deg >= 0 && filter_min_tri_angle_deg < 90)) {
    throw std::invalid_argument("filter_min_tri_angle_deg must lie in [0, 90)");
  }
  if (local_ba_every < 0 || local_ba_num_images < 1 || min_model_size < 2 ||
      !(global_ba_growth > 1)) {
    throw std::invalid_argument(
        "local_ba_every >= 0, local_ba_num_images >= 1, min_model_size >= 2, "
        "global_ba_growth > 1 needed");
  }
  if (local_ba_max_fixed_observations < 0 ||
      local_ba_hold_points_min_fixed < 0) {
    throw std::invalid_argument(
        "local_ba_max_fixed_observations and local_ba_hold_points_min_fixed "
        "must "
        "be >= 0");
  }
  if (prior_pose_min_num_inliers != 0 &&
      (prior_pose_min_num_inliers < 6 ||
       prior_pose_min_num_inliers > abs_pose_min_num_inliers)) {
    throw std::invalid_argument(
        "prior_pose_min_num_inliers must be 0 (off) or lie in [6, "
        "abs_pose_min_num_inliers]");
  }
  if (!(prior_pose_min_inlier_ratio >= 0 && prior_pose_min_inlier_ratio <= 1)) {
    throw std::invalid_argument(
        "prior_pose_min_inlier_ratio must lie in [0, 1]");
  }
  triangulation.Check();
  ba.Check();
  calibration.Check();
  prior_frame.Check();
}

namespace {

class Mapper {
 public:
  Mapper(const MapperInput& input, const IncrementalMapperOptions& options,
         MapperSummary* summary)
      : input_(input), options_(options), summary_(summary) {
    for (const auto& pair : input.pairs) {
      if (!IsUsableTwoViewConfig(pair.config)) continue;
      partners_[pair.image_id1].push_back({pair.image_id2, &pair, false});
      partners_[pair.image_id2].push_back({pair.image_id1, &pair, true});
    }
  }

  std::vector<Reconstruction> Run() {
    std::vector<Reconstruction> models;
    std::set<int64_t> available;
    for (const auto& [id, image] : input_.scene.images) available.insert(id);
    std::set<uint64_t> failed_init_pairs;
    while (available.size() >= 2) {
      Reconstruction rec = input_.scene;
      track_point_.assign(input_.tracks.tracks.size(), -1);
      visible_.clear();
      point_track_.clear();
      registration_.clear();
      Timer init_timer;
      const bool initialized = Initialize(&rec, available, &failed_init_pairs);
      summary_->init_s += init_timer.ElapsedSeconds();
      if (!initialized) break;
      Grow(&rec, available);
      const std::vector<int64_t> registered = rec.RegisteredImageIds();
      for (const int64_t id : registered) available.erase(id);
      registered_before_ += registered.size();
      if (registered.size() >= static_cast<size_t>(options_.min_model_size)) {
        for (const auto& [id, how] : registration_) {
          summary_->registration[input_.scene.images.at(id).name] = how;
        }
        models.push_back(std::move(rec));
      } else {
        Log(fmt::format("model of {} images dropped (min_model_size {})",
                        registered.size(), options_.min_model_size));
        for (const int64_t id : registered) {
          summary_->unregistered[input_.scene.images.at(id).name] =
              "only in a model smaller than min_model_size";
        }
      }
      if (!options_.multiple_models) break;
    }
    std::sort(models.begin(), models.end(),
              [](const Reconstruction& a, const Reconstruction& b) {
                return a.NumRegistered() > b.NumRegistered();
              });
    std::set<int64_t> in_model;
    for (const Reconstruction& m : models) {
      for (const int64_t id : m.RegisteredImageIds()) in_model.insert(id);
    }
    for (const auto& [id, image] : input_.scene.images) {
      if (in_model.count(id)) continue;
      auto& why = summary_->unregistered[image.name];
      if (!partners_.count(id)) {
        why = "no verified pair";
      } else if (why.empty()) {
        why = last_failure_.count(id) ? last_failure_[id]
                                      : "not connected to a model";
      }
    }
    summary_->models = models.size();
    return models;
  }

 private:
  void ReportProgress(const Reconstruction& rec) const {
    if (options_.progress) {
      options_.progress(registered_before_ + rec.NumRegistered(),
                        input_.scene.images.size());
    }
  }

  void Log(const std::string& line) {
    spdlog::info("map: {}", line);
    summary_->log.push_back(line);
  }

  // Track-consistent correspondences of a verified pair.
  std::vector<std::pair<TrackElement, TrackElement>> PairCorrespondences(
      const VerifiedPair& pair) const {
    std::vector<std::pair<TrackElement, TrackElement>> out;
    for (const FeatureMatch& m : pair.inlier_matches) {
      const int32_t t1 = input_.tracks.TrackOf(pair.image_id1, m.idx1);
      if (t1 < 0 || t1 != input_.tracks.TrackOf(pair.image_id2, m.idx2))
        continue;
      out.push_back({{pair.image_id1, m.idx1}, {pair.image_id2, m.idx2}});
    }
    return out;
  }

  bool Initialize(Reconstruction* rec, const std::set<int64_t>& available,
                  std::set<uint64_t>* failed) {
    std::vector<const VerifiedPair*> candidates;
    for (const auto& pair : input_.pairs) {
      if (!IsUsableTwoViewConfig(pair.config)) continue;
      if (!available.count(pair.image_id1) || !available.count(pair.image_id2))
        continue;
      if (pair.inlier_matches.size() <
          static_cast<size_t>(options_.init_min_num_inliers))
        continue;
      candidates.push_back(&pair);
    }
    std::stable_sort(
        candidates.begin(), candidates.end(), [](const auto* a, const auto* b) {
          return a->inlier_matches.size() > b->inlier_matches.size();
        });
    // A sideways baseline first (see TryInitialPair), at each angle; then
    // any.
    for (const bool sideways : {true, false}) {
      double min_angle = options_.init_min_tri_angle_deg;
      for (int level = 0; level < 3; ++level, min_angle /= 2) {
        int tried = 0;
        for (const auto* pair : candidates) {
          if (tried++ >= options_.init_max_pairs_tried) break;
          const uint64_t key = ImagePairId(pair->image_id1, pair->image_id2);
          if (failed->count(key)) continue;
          if (TryInitialPair(rec, *pair, min_angle, sideways)) return true;
        }
      }
    }
    for (const auto* pair : candidates) {
      failed->insert(ImagePairId(pair->image_id1, pair->image_id2));
    }
    ExplainFailedStart(candidates);
    return false;
  }

  // The median pixel shift of a pair's inlier matches.
  double MedianShiftPx(const VerifiedPair& pair) const {
    const SfmImage& image1 = input_.scene.images.at(pair.image_id1);
    const SfmImage& image2 = input_.scene.images.at(pair.image_id2);
    std::vector<double> shifts;
    for (const FeatureMatch& m : pair.inlier_matches) {
      shifts.push_back(
          (image1.points2D[m.idx1] - image2.points2D[m.idx2]).norm());
    }
    return Median(std::move(shifts));
  }

  // Why the images of pairs that could not start a model stay out: pairs
  // whose matches do not move at all (copies of one image, a camera that
  // never moved) have no baseline to triangulate from, which "too few
  // matches" would misstate.
  void ExplainFailedStart(const std::vector<const VerifiedPair*>& candidates) {
    constexpr double kNoParallaxPx = 1.0;
    for (const auto* pair : candidates) {
      const double shift = MedianShiftPx(*pair);
      const std::string why =
          shift < kNoParallaxPx
              ? fmt::format(
                    "no baseline: its verified pairs show the scene from one "
                    "place (median shift {:.1f} px: copies of one image, or a "
                    "camera that did not move)",
                    shift)
              : "in no pair that could start a model (too small a "
                "triangulation angle or too few points)";
      for (const int64_t id : {pair->image_id1, pair->image_id2}) {
        auto [it, fresh] = last_failure_.try_emplace(id, why);
        // One pair with parallax is enough to say the baseline is not it.
        if (!fresh && shift >= kNoParallaxPx &&
            it->second.starts_with("no baseline")) {
          it->second = why;
        }
      }
    }
  }

  // With `sideways`, the baseline must make 60 deg or more with both
  // optical axes: a pair moving along its viewing direction (an oblique
  // looking ahead along the strip) sees its points move radially, and such
  // a start lets focal length and distortion trade against depth (the
  // 500-image sparse block began with two backward obliques and drifted).
  static bool IsSideways(const Rigid3d& cam2_from_cam1) {
    // The baseline in camera 1 (centre 2 = -R^T t) and in camera 2 (t).
    const Eigen::Vector3d t = cam2_from_cam1.translation.normalized();
    const Eigen::Vector3d b1 = -(cam2_from_cam1.rotation.conjugate() * t);
    const double cos_max = std::cos(60.0 * M_PI / 180.0);
    return std::abs(b1.z()) <= cos_max && std::abs(t.z()) <= cos_max;
  }

  // A two-view model of the pair from one relative pose: its points (by
  // track) and their median triangulation angle.
  struct TwoViewModel {
    std::vector<std::pair<int32_t, TriangulatedTrack>> points;
    double median_angle_deg = 0;
  };

  TwoViewModel TriangulatePair(
      const Reconstruction& rec, const VerifiedPair& pair,
      const std::vector<std::pair<TrackElement, TrackElement>>& corr) const {
    const SfmImage& image1 = rec.images.at(pair.image_id1);
    const SfmImage& image2 = rec.images.at(pair.image_id2);
    TwoViewModel model;
    std::vector<double> angles;
    for (const auto& [a, b] : corr) {
      const auto x = TriangulateTrack(rec, {a, b}, options_.triangulation);
      if (!x || x->inliers.size() < 2) continue;
      angles.push_back(
          TriangulationAngleDeg(x->xyz, image1.Center(), image2.Center()));
      model.points.push_back(
          {input_.tracks.TrackOf(pair.image_id1, a.point2D_idx), *x});
    }
    if (!angles.empty()) {
      std::nth_element(angles.begin(), angles.begin() + angles.size() / 2,
                       angles.end());
      model.median_angle_deg = angles[angles.size() / 2];
    }
    return model;
  }

  // The reprojection RMSE of a two-view model after its bundle adjustment,
  // and the second image's adjusted pose; the reconstruction is left as it
  // was.
  std::pair<double, Rigid3d> AdjustedTwoViewRmse(Reconstruction* rec,
                                                 const VerifiedPair& pair,
                                                 const TwoViewModel& model) {
    std::vector<int64_t> ids;
    for (const auto& [track, x] : model.points) {
      ids.push_back(rec->AddPoint(x.xyz, x.inliers));
    }
    BundleAdjustmentConfig config;
    config.variable_images = {pair.image_id1, pair.image_id2};
    config.gauge_image1 = pair.image_id1;
    config.gauge_image2 = pair.image_id2;
    BundleAdjustmentOptions ba = options_.ba;
    ba.max_num_iterations = kInitMaxIterations;
    SfmImage& image1 = rec->images.at(pair.image_id1);
    SfmImage& image2 = rec->images.at(pair.image_id2);
    const Rigid3d start = image2.cam_from_world;
    const ImageMotion motion1 = image1.motion, motion2 = image2.motion;
    const double rmse = BundleAdjust(ba, config, rec).final_rmse_px;
    const Rigid3d adjusted = image2.cam_from_world;
    // Each hypothesis from the same start, its velocities too.
    image2.cam_from_world = start;
    image1.motion = motion1;
    image2.motion = motion2;
    image1.motion_held = image2.motion_held = false;
    for (const int64_t id : ids) rec->DeletePoint(id);
    return {rmse, adjusted};
  }

  // The pair's relative pose: of the hypotheses, the one whose two-view
  // bundle adjustment fits best (poses and points left as they were).
  static constexpr size_t kInitSamplePoints = 600;
  static constexpr int kInitMaxIterations = 50;
  struct InitialPairFit {
    bool ok = false;
    Rigid3d cam2_from_cam1;
    double rmse_px = 0, median_angle_deg = 0;
    int hypotheses = 0;  // adjusted
  };

  InitialPairFit FitInitialPair(Reconstruction* rec, const VerifiedPair& pair) {
    InitialPairFit fit;
    const auto corr = PairCorrespondences(pair);
    if (corr.size() < static_cast<size_t>(options_.init_min_num_inliers))
      return fit;
    SfmImage& image1 = rec->images.at(pair.image_id1);
    SfmImage& image2 = rec->images.at(pair.image_id2);
    const CameraIntrinsics& c1 = rec->cameras.at(image1.camera_id).intrinsics;
    const CameraIntrinsics& c2 = rec->cameras.at(image2.camera_id).intrinsics;
    std::vector<cv::Point2d> n1, n2;
    for (const auto& [a, b] : corr) {
      const Eigen::Vector3d r1 = c1.PixelToRay(image1.points2D[a.point2D_idx]);
      const Eigen::Vector3d r2 = c2.PixelToRay(image2.points2D[b.point2D_idx]);
      n1.emplace_back(r1.x(), r1.y());
      n2.emplace_back(r2.x(), r2.y());
    }
    const double f = 0.5 * (c1.focal_px + c2.focal_px);
    // OpenCV's RANSAC draws from its thread's generator, whose state depends
    // on what ran on the thread before: seeded by the pair.
    cv::theRNG().state =
        0x2545f4914f6cdd1dULL ^ ImagePairId(pair.image_id1, pair.image_id2);
    const std::vector<Rigid3d> hypotheses =
        RelativePoseHypotheses(n1, n2, options_.triangulation.max_error_px / f);
    image1.cam_from_world = Rigid3d();
    image1.registered = image2.registered = true;
    // Hypotheses compared on a sample of the correspondences (a few hundred
    // points tell the basins apart: 0.36 against 0.62 px), each that
    // triangulates a quarter of them at least (a pose with the points
    // behind a camera keeps few, and those fit well). Not by the count
    // beyond that: the true pose of a short baseline loses more points to
    // the minimum triangulation angle than a wrong twin does.
    std::vector<std::pair<TrackElement, TrackElement>> sample;
    const size_t stride = std::max<size_t>(1, corr.size() / kInitSamplePoints);
    for (size_t i = 0; i < corr.size(); i += stride) sample.push_back(corr[i]);
    fit.rmse_px = std::numeric_limits<double>::infinity();
    for (const Rigid3d& cam2_from_cam1 : hypotheses) {
      image2.cam_from_world = cam2_from_cam1;
      const TwoViewModel model = TriangulatePair(*rec, pair, sample);
      if (model.points.size() < sample.size() / 4) continue;
      ++fit.hypotheses;
      const auto [rmse, pose] = AdjustedTwoViewRmse(rec, pair, model);
      if (rmse >= fit.rmse_px) continue;
      fit.rmse_px = rmse;
      fit.cam2_from_cam1 = pose;
    }
    if (fit.hypotheses > 0) {
      image2.cam_from_world = fit.cam2_from_cam1;
      const TwoViewModel model = TriangulatePair(*rec, pair, corr);
      fit.median_angle_deg = model.median_angle_deg;
      fit.ok = model.points.size() >=
               static_cast<size_t>(options_.init_min_num_inliers);
    }
    image1.registered = image2.registered = false;
    return fit;
  }

  bool TryInitialPair(Reconstruction* rec, const VerifiedPair& pair,
                      double min_angle, bool sideways) {
    const uint64_t key = ImagePairId(pair.image_id1, pair.image_id2);
    auto it = initial_fits_.find(key);
    if (it == initial_fits_.end()) {
      it = initial_fits_.emplace(key, FitInitialPair(rec, pair)).first;
    }
    const InitialPairFit& fit = it->second;
    if (!fit.ok || fit.median_angle_deg < min_angle ||
        (sideways && !IsSideways(fit.cam2_from_cam1))) {
      return false;
    }
    SfmImage& image1 = rec->images.at(pair.image_id1);
    SfmImage& image2 = rec->images.at(pair.image_id2);
    image1.cam_from_world = Rigid3d();
    image2.cam_from_world = fit.cam2_from_cam1;
    image1.registered = image2.registered = true;
    const auto corr = PairCorrespondences(pair);
    const TwoViewModel model = TriangulatePair(*rec, pair, corr);
    for (const auto& [track, x] : model.points) {
      SetTrackPoint(track, rec->AddPoint(x.xyz, x.inliers));
    }
    gauge1_ = pair.image_id1;
    gauge2_ = pair.image_id2;
    for (const int64_t id : {pair.image_id1, pair.image_id2}) {
      registration_[id] = {
          "initial pair", model.points.size(), corr.size(), {}};
    }
    Log(
        fmt::format("initial pair {} - {}: {} points, median angle {:.1f} deg "
                    "(the best fit of {} relative poses, {:.3f} px)",
                    image1.name, image2.name, model.points.size(),
                    model.median_angle_deg, fit.hypotheses, fit.rmse_px));
    GlobalBundleAdjust(rec, /*refine_intrinsics=*/false);
    last_global_size_ = 2;
    ReportProgress(*rec);
    return true;
  }

  // Unregistered images by the number of their features whose track has a
  // point, most first.
  std::vector<std::pair<size_t, int64_t>> NextImages(
      const Reconstruction& rec, const std::set<int64_t>& available) const {
    std::vector<std::pair<size_t, int64_t>> ranked;
    for (const int64_t id : available) {
      const SfmImage& image = rec.images.at(id);
      if (image.registered) continue;
      auto it = visible_.find(id);
      if (it != visible_.end() && it->second > 0) {
        ranked.push_back({it->second, id});
      }
    }
    std::sort(ranked.rbegin(), ranked.rend());
    return ranked;
  }

  // How many of an image's verified partners are registered.
  size_t RegisteredPartners(const Reconstruction& rec, int64_t image_id) const {
    auto it = partners_.find(image_id);
    if (it == partners_.end()) return 0;
    size_t n = 0;
    for (const Partner& p : it->second)
      n += rec.images.at(p.image_id).registered;
    return n;
  }

  // The fewest 2D-3D correspondences worth a registration: fewer for an
  // image with a GNSS prior when the priors may support it.
  size_t MinCorrespondences(const SfmImage& image, bool with_priors) const {
    const int prior_min = options_.prior_pose_min_num_inliers;
    return static_cast<size_t>(with_priors && image.prior_center &&
                                       prior_min > 0
                                   ? prior_min
                                   : options_.abs_pose_min_num_inliers);
  }

  // At an image's last failure: its visible count and registered partners
  // (a new partner brings correspondences the visible count may not show).
  using TriedAt = std::map<int64_t, std::pair<size_t, size_t>>;

  void Grow(Reconstruction* rec, const std::set<int64_t>& available) {
    TriedAt tried_at, tried_with_priors;
    size_t since_local = 0;
    GrowUntilStuck(rec, available, &tried_at, &tried_with_priors, &since_local);
    GlobalBundleAdjust(rec, /*refine_intrinsics=*/true);
    // Once more, every image that failed: the adjustment moved the points
    // and refined the cameras since their last try.
    tried_at.clear();
    tried_with_priors.clear();
    if (GrowUntilStuck(rec, available, &tried_at, &tried_with_priors,
                       &since_local) > 0) {
      GlobalBundleAdjust(rec, /*refine_intrinsics=*/true);
    }
    Log(fmt::format("model: {} images, {} points", rec->NumRegistered(),
                    rec->points().size()));
  }

  // Registers images until none registers, the best ranked first, re-ranked
  // after each; the priors' support is sought only when no image registers
  // on its 2D-3D correspondences alone. How many were registered.
  size_t GrowUntilStuck(Reconstruction* rec, const std::set<int64_t>& available,
                        TriedAt* tried_at, TriedAt* tried_with_priors,
                        size_t* since_local) {
    size_t registered = 0;
    while (
        RegisterNext(rec, available, false, tried_at, since_local) ||
        (options_.prior_pose_min_num_inliers > 0 &&
         RegisterNext(rec, available, true, tried_with_priors, since_local))) {
      ++registered;
    }
    return registered;
  }

  // The best ranked image that registers, triangulated and adjusted.
  bool RegisterNext(Reconstruction* rec, const std::set<int64_t>& available,
                    bool with_priors, TriedAt* tried_at, size_t* since_local) {
    for (const auto& [visible, id] : NextImages(*rec, available)) {
      const size_t needed = MinCorrespondences(rec->images.at(id), with_priors);
      if (visible < needed) {
        if (!with_priors) {
          last_failure_[id] = fmt::format(
              "too few 2D-3D correspondences ({} < {})", visible, needed);
        }
        continue;
      }
      const size_t partners = RegisteredPartners(*rec, id);
      auto it = tried_at->find(id);
      if (it != tried_at->end() && visible < it->second.first * 1.2 &&
          partners <= it->second.second) {
        continue;
      }
      Timer step;
      const bool ok = RegisterImage(rec, id, with_priors);
      summary_->registration_s += step.ElapsedSeconds();
      if (!ok) {
        (*tried_at)[id] = {visible, partners};
        continue;
      }
      step.Restart();
      TriangulateImage(rec, id);
      summary_->triangulation_s += step.ElapsedSeconds();
      if (options_.local_ba_every > 0 &&
          ++*since_local >= static_cast<size_t>(options_.local_ba_every)) {
        *since_local = 0;
        LocalBundleAdjust(rec, id);
      }
      if (rec->NumRegistered() >=
          options_.global_ba_growth * last_global_size_) {
        GlobalBundleAdjust(rec, /*refine_intrinsics=*/true);
        last_global_size_ = rec->NumRegistered();
      }
      return true;
    }
    return false;
  }

  // An image's 2D-3D correspondences: features whose track has a point that
  // a direct match supports (SupportedFeatures).
  struct Correspondences {
    std::vector<Eigen::Vector2d> pixels;
    std::vector<Eigen::Vector3d> points;
    std::vector<std::pair<uint32_t, int64_t>> features;  // feature, point
  };

  Correspondences CorrespondencesOf(const Reconstruction& rec,
                                    int64_t image_id) const {
    Correspondences c;
    const SfmImage& image = rec.images.at(image_id);
    const auto& tracks = input_.tracks.feature_track.at(image_id);
    const std::vector<bool> supported = SupportedFeatures(rec, image_id);
    for (uint32_t i = 0; i < tracks.size(); ++i) {
      if (!supported[i]) continue;
      const int64_t pid = track_point_[tracks[i]];
      c.pixels.push_back(image.points2D[i]);
      c.points.push_back(rec.point(pid).xyz);
      c.features.push_back({i, pid});
    }
    return c;
  }

  // The model tied to its priors, when the image has priors it could be
  // checked against and their support is sought.
  std::optional<PriorFrame> FrameForPriors(const Reconstruction& rec,
                                           const SfmImage& image,
                                           bool with_priors) const {
    if (!with_priors || options_.prior_pose_min_num_inliers <= 0 ||
        !image.prior_center)
      return std::nullopt;
    PriorFrame frame = TiePriorFrame(options_.prior_frame, rec);
    if (!frame.ok) return std::nullopt;
    return frame;
  }

  // The pose by RANSAC, else (the priors tied) from the pose the priors give.
  std::optional<Rigid3d> EstimatePose(const CameraIntrinsics& camera,
                                      const Correspondences& c,
                                      const SfmImage& image,
                                      const std::optional<PriorFrame>& frame,
                                      size_t* inliers) const {
    const size_t needed = MinCorrespondences(image, frame.has_value());
    std::optional<Rigid3d> pose =
        EstimateAbsolutePose(camera, c.pixels, c.points,
                             options_.abs_pose_max_error_px, needed, inliers);
    if (!pose && frame && image.prior_rotation) {
      size_t from_priors = 0;
      pose = RefineAbsolutePoseFrom(
          camera, c.pixels, c.points, PoseFromPriors(*frame, image),
          options_.abs_pose_max_error_px, needed, &from_priors);
      if (pose) *inliers = from_priors;
    }
    return pose;
  }

  // Observations of the registered pose within the RANSAC error, added to
  // their points; how many.
  size_t AddAgreeingObservations(Reconstruction* rec, int64_t image_id,
                                 const Correspondences& c) {
    size_t kept = 0;
    for (const auto& [feature, pid] : c.features) {
      const TrackElement e{image_id, feature};
      if (rec->ReprojectionError(rec->point(pid).xyz, e) <=
          options_.abs_pose_max_error_px) {
        rec->AddObservation(pid, e);
        ++kept;
      }
    }
    return kept;
  }

  void Unregister(Reconstruction* rec, int64_t image_id) {
    SfmImage& image = rec->images.at(image_id);
    std::vector<int64_t> touched;
    for (size_t i = 0; i < image.point3D_ids.size(); ++i) {
      if (image.point3D_ids[i] >= 0) {
        touched.push_back(image.point3D_ids[i]);
        rec->DeleteObservation(image.point3D_ids[i], {image_id, uint32_t(i)});
      }
    }
    image.registered = false;
    SyncTrackPoints(*rec, touched);
  }

  // The rule that accepts `kept` agreeing observations of `total` for the
  // image's pose: "2D-3D" on their own, "priors" with fewer and a pose
  // that agrees with the priors; empty (and `why`) when neither does.
  std::string AcceptingRule(const SfmImage& image,
                            const std::optional<PriorFrame>& frame, size_t kept,
                            size_t total, PriorAgreement* agreed,
                            std::string* why) const {
    if (kept >= static_cast<size_t>(options_.abs_pose_min_num_inliers) &&
        kept >= options_.abs_pose_min_inlier_ratio * total) {
      return "2D-3D";
    }
    *why = fmt::format("pose estimation failed ({} of {} agree)", kept, total);
    if (!frame || kept < MinCorrespondences(image, true) ||
        kept < options_.prior_pose_min_inlier_ratio * total) {
      return "";
    }
    *agreed = AgreementWithPriors(*frame, image, image.cam_from_world);
    const bool center_ok =
        agreed->center_sigmas <= options_.prior_frame.max_center_sigmas;
    const bool rotation_ok =
        agreed->rotation_error_deg <= options_.prior_frame.max_rotation_deg;
    if (center_ok && rotation_ok) return "priors";
    *why += fmt::format(
        ", and its priors disagree: centre {:.1f} m ({:.1f} sigma) from its "
        "GNSS prior",
        agreed->center_error_m, agreed->center_sigmas);
    if (agreed->rotation_error_deg >= 0) {
      *why += fmt::format(", {:.1f} deg from its attitude prior",
                          agreed->rotation_error_deg);
    }
    return "";
  }

  bool RegisterImage(Reconstruction* rec, int64_t image_id, bool with_priors) {
    SfmImage& image = rec->images.at(image_id);
    const CameraIntrinsics& camera =
        rec->cameras.at(image.camera_id).intrinsics;
    const Correspondences c = CorrespondencesOf(*rec, image_id);
    const std::optional<PriorFrame> frame =
        FrameForPriors(*rec, image, with_priors);
    if (with_priors && !frame) return false;  // nothing to check it against
    size_t inliers = 0;
    const std::optional<Rigid3d> pose =
        EstimatePose(camera, c, image, frame, &inliers);
    if (!pose) {
      last_failure_[image_id] =
          fmt::format("pose estimation failed ({} inliers of {})", inliers,
                      c.points.size());
      return false;
    }
    image.cam_from_world = *pose;
    image.registered = true;
    const size_t kept = AddAgreeingObservations(rec, image_id, c);
    PriorAgreement agreed;
    std::string why;
    const std::string rule =
        AcceptingRule(image, frame, kept, c.features.size(), &agreed, &why);
    if (rule.empty()) {
      Unregister(rec, image_id);
      last_failure_[image_id] = why;
      return false;
    }
    last_failure_.erase(image_id);
    registration_[image_id] = {rule, kept, c.features.size(), agreed};
    spdlog::info("map: registered {} ({} of {} correspondences{}), {} images",
                 image.name, kept, c.features.size(),
                 rule == "priors" ? ", supported by its priors" : "",
                 rec->NumRegistered());
    ReportProgress(*rec);
    return true;
  }

  // The features of an image whose track's point is observed by a feature
  // of a registered image matched to it directly. Other features of the
  // track are not evidence: a wrong match can join the tracks of two
  // points, whose point is then the other one's (the observations of a
  // registered image that did not reproject stay without a point).
  std::vector<bool> SupportedFeatures(const Reconstruction& rec,
                                      int64_t image_id) const {
    const auto& tracks = input_.tracks.feature_track.at(image_id);
    std::vector<bool> supported(tracks.size(), false);
    auto it = partners_.find(image_id);
    if (it == partners_.end()) return supported;
    for (const Partner& partner : it->second) {
      const SfmImage& other = rec.images.at(partner.image_id);
      if (!other.registered) continue;
      for (const FeatureMatch& m : partner.pair->inlier_matches) {
        const uint32_t mine = partner.swapped ? m.idx2 : m.idx1;
        const uint32_t theirs = partner.swapped ? m.idx1 : m.idx2;
        const int64_t pid = other.point3D_ids[theirs];
        if (pid >= 0 && tracks[mine] >= 0 &&
            track_point_[tracks[mine]] == pid) {
          supported[mine] = true;
        }
      }
    }
    return supported;
  }

  // New points from the tracks of this image's features.
  size_t TriangulateImage(Reconstruction* rec, int64_t image_id) {
    const auto& tracks = input_.tracks.feature_track.at(image_id);
    size_t created = 0;
    for (const int32_t t : tracks) {
      if (t >= 0) created += TriangulateOrExtend(rec, t);
    }
    return created;
  }

  // Triangulates a track without a point; adds the unassigned registered
  // elements of a track with one when they reproject within the error.
  size_t TriangulateOrExtend(Reconstruction* rec, int32_t t) {
    const int64_t pid = TriangulateOrExtendTrack(
        rec, input_.tracks.tracks[t], track_point_[t],
        options_.filter_max_error_px, options_.ignore_two_view_tracks ? 3 : 2,
        options_.triangulation);
    if (pid < 0) return 0;
    SetTrackPoint(t, pid);
    return 1;
  }

  // The point of track t (-1: none), keeping the per-image counts of
  // features whose track has a point (the ranking of NextImages) current.
  void SetTrackPoint(int32_t t, int64_t pid) {
    const bool had = track_point_[t] >= 0, has = pid >= 0;
    if (had) point_track_.erase(track_point_[t]);
    if (has) point_track_[pid] = t;
    track_point_[t] = pid;
    if (had == has) return;
    for (const TrackElement& e : input_.tracks.tracks[t]) {
      size_t& n = visible_[e.image_id];
      n = has ? n + 1 : n - 1;
    }
  }

  // Forgets points that filtering deleted.
  void SyncTrackPoints(const Reconstruction& rec) {
    for (size_t t = 0; t < track_point_.size(); ++t) {
      if (track_point_[t] >= 0 && !rec.points().count(track_point_[t])) {
        SetTrackPoint(static_cast<int32_t>(t), -1);
      }
    }
  }
  // The same for these candidates only (after a local filter).
  void SyncTrackPoints(const Reconstruction& rec,
                       const std::vector<int64_t>& candidates) {
    for (const int64_t pid : candidates) {
      if (rec.points().count(pid)) continue;
      auto it = point_track_.find(pid);
      if (it != point_track_.end()) SetTrackPoint(it->second, -1);
    }
  }

  BundleAdjustmentConfig BaseConfig() const {
    BundleAdjustmentConfig config;
    config.gauge_image1 = gauge1_;
    config.gauge_image2 = gauge2_;
    return config;
  }

  void LocalBundleAdjust(Reconstruction* rec, int64_t image_id) {
    Timer timer;
    LocalBundleAdjustImpl(rec, image_id);
    summary_->local_ba_s += timer.ElapsedSeconds();
  }

  void LocalBundleAdjustImpl(Reconstruction* rec, int64_t image_id) {
    // The new image and the registered images sharing most points with it.
    std::map<int64_t, size_t> shared;
    for (const int64_t pid : rec->images.at(image_id).point3D_ids) {
      if (pid < 0) continue;
      for (const TrackElement& e : rec->point(pid).track) {
        if (e.image_id != image_id) ++shared[e.image_id];
      }
    }
    std::vector<std::pair<size_t, int64_t>> ranked;
    for (const auto& [id, n] : shared) ranked.push_back({n, id});
    std::sort(ranked.rbegin(), ranked.rend());
    BundleAdjustmentConfig config = BaseConfig();
    config.variable_images.insert(image_id);
    for (size_t i = 0; i < ranked.size() &&
                       i < static_cast<size_t>(options_.local_ba_num_images);
         ++i) {
      config.variable_images.insert(ranked[i].second);
    }
    config.max_constant_observations_per_point =
        options_.local_ba_max_fixed_observations;
    config.hold_points_min_constant_observations =
        options_.local_ba_hold_points_min_fixed;
    config.focus_image = image_id;
    config.compute_rmse = spdlog::should_log(spdlog::level::debug);
    BundleAdjustmentOptions ba = options_.ba;
    ba.max_num_iterations = options_.local_ba_max_iterations;
    const BundleAdjustmentSummary s = BundleAdjust(ba, config, rec);
    spdlog::debug("map: local BA {}", s.BriefReport());
    summary_->local_ba_times += s.times;
    ++summary_->local_ba_runs;
    std::vector<int64_t> points;
    for (const int64_t id : config.variable_images) {
      for (const int64_t pid : rec->images.at(id).point3D_ids) {
        if (pid >= 0) points.push_back(pid);
      }
    }
    std::sort(points.begin(), points.end());
    points.erase(std::unique(points.begin(), points.end()), points.end());
    rec->FilterPoints(points, options_.filter_max_error_px,
                      options_.filter_min_tri_angle_deg);
    SyncTrackPoints(*rec, points);
  }

  void GlobalBundleAdjust(Reconstruction* rec, bool refine_intrinsics) {
    Timer timer;
    GlobalBundleAdjustImpl(rec, refine_intrinsics);
    summary_->global_ba_s += timer.ElapsedSeconds();
  }

  // Each camera's intrinsics and calibration status (debug level).
  void LogCameras(const Reconstruction& rec) const {
    if (!spdlog::should_log(spdlog::level::debug)) return;
    for (const auto& [id, camera] : rec.cameras) {
      const CameraIntrinsics& k = camera.intrinsics;
      auto it = summary_->calibration.cameras.find(id);
      spdlog::debug(
          "map: camera {}: f {:.1f} c ({:.1f}, {:.1f}) k {:.4f} {:.4f} {:.4f} "
          "({})",
          id, k.focal_px, k.cx, k.cy, k.k1, k.k2, k.k3,
          CalibrationStatusName(
              it == summary_->calibration.cameras.end()
                  ? CameraCalibrationState::Status::kNotRefined
                  : it->second.status));
    }
  }

  void GlobalBundleAdjustImpl(Reconstruction* rec, bool refine_intrinsics) {
    for (int round = 0; round < options_.global_ba_max_refinements; ++round) {
      BundleAdjustmentConfig config = BaseConfig();
      const std::vector<int64_t> ids = rec->RegisteredImageIds();
      config.variable_images.insert(ids.begin(), ids.end());
      config.refine_intrinsics = refine_intrinsics;
      BundleAdjustmentOptions ba = options_.ba;
      ba.max_num_iterations = options_.global_ba_max_iterations;
      const BundleAdjustmentSummary s = BundleAdjustWithSelfCalibration(
          options_.calibration, ba, config, rec, &summary_->calibration);
      ++summary_->global_ba_runs;
      const size_t before = rec->NumObservations();
      const size_t removed = rec->FilterPoints(
          options_.filter_max_error_px, options_.filter_min_tri_angle_deg);
      SyncTrackPoints(*rec);
      // Retriangulate and complete tracks with the refined poses.
      size_t created = 0;
      for (size_t t = 0; t < input_.tracks.tracks.size(); ++t) {
        created += TriangulateOrExtend(rec, static_cast<int32_t>(t));
      }
      spdlog::info(
          "map: global BA {}; {} observations filtered, {} points "
          "retriangulated",
          s.BriefReport(), removed, created);
      spdlog::debug("map: global BA time: {}", s.times.Report());
      summary_->global_ba_times += s.times;
      LogCameras(*rec);
      const double change =
          before ? static_cast<double>(removed + created) / before : 0.0;
      if (change < 0.001) break;
    }
  }

  const MapperInput& input_;
  const IncrementalMapperOptions& options_;
  MapperSummary* summary_;
  // Per image: its verified pairs (the other image; swapped: this image is
  // the pair's second).
  struct Partner {
    int64_t image_id;
    const VerifiedPair* pair;
    bool swapped;
  };
  std::map<int64_t, std::vector<Partner>> partners_;
  std::vector<int64_t> track_point_;
  std::map<int64_t, size_t> visible_;  // image: features with a point
  std::unordered_map<int64_t, int32_t> point_track_;  // point: its track
  std::map<int64_t, std::string> last_failure_;
  std::map<int64_t, ImageRegistration> registration_;  // this model's
  std::map<uint64_t, InitialPairFit> initial_fits_;    // by image pair
  int64_t gauge1_ = -1, gauge2_ = -1;
  size_t last_global_size_ = 2;
  size_t registered_before_ = 0;  // images in the models finished so far
};

}  // namespace

std::vector<Reconstruction> RunIncrementalMapper(
    const MapperInput& input, const IncrementalMapperOptions& options,
    MapperSummary* summary) {
  options.Check();
  Timer timer;
  MapperSummary local;
  if (!summary) summary = &local;
  Mapper mapper(input, options, summary);
  std::vector<Reconstruction> models = mapper.Run();
  summary->time_s = timer.ElapsedSeconds();
  return models;
}

}  // namespace obsfm
