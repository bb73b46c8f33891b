#include "obsfm/sfm/global/global_mapper.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>

#include "obsfm/sfm/estimators/absolute_pose.h"
#include "obsfm/sfm/estimators/pair_poses.h"
#include "obsfm/sfm/georeferencing/georeference.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/threading.h"
#include "obsfm/util/timer.h"
#include "obsfm/util/union_find.h"

namespace obsfm {
namespace {

class GlobalMapper {
 public:
  GlobalMapper(const MapperInput& input, const GlobalMapperOptions& options,
               MapperSummary* summary, GlobalMapperReport* report)
      : input_(input), options_(options), summary_(summary), report_(report) {
    SetMinTrackLengths();
  }

  std::vector<Reconstruction> Run() {
    std::vector<PairPose> poses = RelativePoses();
    RotationAveragingResult rotations = AverageRotations(poses);
    if (ReadmitDroppedPairs(rotations, &poses) > 0) {
      rotations = AverageRotations(poses);
    }
    ReportRejectedPriors(rotations);
    LogDroppedBridges();
    std::vector<std::vector<int64_t>> components = Components(rotations);
    if (rotations.used_priors) components = {OneFrame(components, &rotations)};
    std::vector<Reconstruction> models;
    for (const std::vector<int64_t>& component : components) {
      if (!models.empty() && !options_.multiple_models) {
        for (const int64_t id : component) {
          Unregister(id,
                     "not in the largest view-graph component "
                     "(--single-model)");
        }
        continue;
      }
      if (component.size() < static_cast<size_t>(options_.min_model_size)) {
        for (const int64_t id : component) {
          Unregister(id,
                     fmt::format("only in a view-graph component of {} "
                                 "images (min_model_size {})",
                                 component.size(), options_.min_model_size));
        }
        continue;
      }
      std::optional<Reconstruction> rec =
          BuildModel(component, poses, rotations);
      if (rec && rec->NumRegistered() >=
                     static_cast<size_t>(options_.min_model_size)) {
        models.push_back(std::move(*rec));
      }
      if (options_.progress) {
        size_t done = 0;
        for (const Reconstruction& m : models) done += m.NumRegistered();
        options_.progress(done, input_.scene.images.size());
      }
    }
    std::sort(models.begin(), models.end(),
              [](const Reconstruction& a, const Reconstruction& b) {
                return a.NumRegistered() > b.NumRegistered();
              });
    ReportUnplaced(models, poses);
    for (const Reconstruction& m : models) {
      for (const int64_t id : m.RegisteredImageIds()) {
        const SfmImage& image = m.images.at(id);
        summary_->registration[image.name] = {
            reposed_.count(id) ? "2D-3D" : "view graph",
            image.NumPoints3D(),
            0,
            {}};
      }
    }
    summary_->models = models.size();
    return models;
  }

 private:
  void Log(const std::string& line) {
    spdlog::info("map: {}", line);
    summary_->log.push_back(line);
  }

  void Unregister(int64_t id, const std::string& why) {
    summary_->unregistered[input_.scene.images.at(id).name] = why;
  }

  // Step 1, in parallel over the pairs.
  std::vector<PairPose> RelativePoses() {
    Timer timer;
    const size_t n = input_.pairs.size();
    std::vector<std::optional<PairPose>> found(n);
    ParallelFor(n, ResolveNumThreads(options_.num_threads),
                [&](size_t begin, size_t end) {
                  for (size_t i = begin; i < end; ++i) {
                    found[i] = EstimatePairPose(input_.scene, input_.pairs[i],
                                                options_.relative_pose,
                                                options_.use_attitude_priors);
                    if (found[i]) found[i]->pair = i;
                  }
                });
    std::vector<PairPose> poses;
    for (const auto& p : found) {
      if (!p) continue;
      poses.push_back(*p);
      report_->relative_poses_from_prior += p->from_prior ? 1 : 0;
    }
    report_->pairs = n;
    report_->relative_poses = poses.size();
    report_->relative_pose_s = timer.ElapsedSeconds();
    Log(
        fmt::format("{} relative poses of {} verified pairs ({} twins chosen "
                    "by the attitude priors) in {:.2f} s",
                    poses.size(), n, report_->relative_poses_from_prior,
                    report_->relative_pose_s));
    return poses;
  }

  // The pairs the averaging dropped, their relative pose estimated again
  // towards the averaged rotations (the twin closest to them: over nearly
  // planar ground the essential matrix of two obliques along a strip can
  // return the wrong twin, and a dropped pair can split images off); those
  // that then agree replace the dropped. Returns how many.
  size_t ReadmitDroppedPairs(const RotationAveragingResult& rotations,
                             std::vector<PairPose>* poses) {
    std::vector<size_t> dropped;
    for (const auto& [e, residual] : rotations.dropped) dropped.push_back(e);
    std::vector<std::optional<PairPose>> again(dropped.size());
    const double bound = options_.rotation_averaging.max_relative_error_deg;
    ParallelFor(dropped.size(), ResolveNumThreads(options_.num_threads),
                [&](size_t begin, size_t end) {
                  for (size_t i = begin; i < end; ++i) {
                    const PairPose& old = (*poses)[dropped[i]];
                    const VerifiedPair& pair = input_.pairs[old.pair];
                    auto q1 = rotations.rotations.find(pair.image_id1);
                    auto q2 = rotations.rotations.find(pair.image_id2);
                    if (q1 == rotations.rotations.end() ||
                        q2 == rotations.rotations.end()) {
                      continue;
                    }
                    const Eigen::Quaterniond target =
                        q2->second * q1->second.conjugate();
                    again[i] = EstimatePairPose(input_.scene, pair,
                                                options_.relative_pose, false,
                                                &target, bound / 2);
                    if (again[i]) again[i]->pair = old.pair;
                  }
                });
    size_t readmitted = 0;
    for (size_t i = 0; i < dropped.size(); ++i) {
      if (!again[i]) continue;
      (*poses)[dropped[i]] = *again[i];
      ++readmitted;
    }
    report_->pairs_readmitted = readmitted;
    if (!dropped.empty()) {
      Log(
          fmt::format("{} of the {} dropped pairs agree with the averaged "
                      "rotations once estimated towards them: averaging "
                      "again",
                      readmitted, dropped.size()));
    }
    return readmitted;
  }

  // Step 2.
  RotationAveragingResult AverageRotations(const std::vector<PairPose>& poses) {
    report_->dropped_pairs.clear();
    std::vector<RelativeRotation> relative;
    for (const PairPose& p : poses) {
      const VerifiedPair& pair = input_.pairs[p.pair];
      relative.push_back({pair.image_id1, pair.image_id2,
                          p.cam2_from_cam1.rotation,
                          static_cast<double>(p.inliers)});
    }
    std::map<int64_t, Eigen::Quaterniond> priors;
    if (options_.use_attitude_priors) {
      for (const auto& [id, image] : input_.scene.images) {
        if (image.prior_rotation) priors[id] = *image.prior_rotation;
      }
    }
    RotationAveragingOptions ra = options_.rotation_averaging;
    ra.num_threads = options_.num_threads;
    RotationAveragingResult result =
        obsfm::AverageRotations(relative, priors, ra);
    report_->rotations_from_priors = result.used_priors;
    report_->rotation_averaging_rounds = result.rounds;
    report_->relative_rotation_sigma_deg = result.relative_sigma_deg;
    report_->rotation_averaging_s = result.time_s;
    for (const auto& [e, residual] : result.dropped) {
      const VerifiedPair& pair = input_.pairs[poses[e].pair];
      report_->dropped_pairs.push_back(
          {input_.scene.images.at(pair.image_id1).name,
           input_.scene.images.at(pair.image_id2).name, residual,
           result.dropped_bridges.count(e) > 0});
    }
    double s2 = 0;
    size_t kept = 0;
    std::set<size_t> dropped;
    for (const auto& d : result.dropped) dropped.insert(d.first);
    for (size_t e = 0; e < relative.size(); ++e) {
      if (dropped.count(e) || std::isnan(result.residual_deg[e])) continue;
      s2 += result.residual_deg[e] * result.residual_deg[e];
      ++kept;
    }
    report_->rotation_rms_residual_deg = kept ? std::sqrt(s2 / kept) : 0;
    Log(fmt::format(
        "rotation averaging{}: {} images, {} relative rotations kept "
        "({:.3f} deg RMS; sigma {:.3f} deg at {:.0f} inliers), {} dropped ({} "
        "bridges at odds with the priors beyond them), {} rounds, {:.2f} s",
        result.used_priors ? " from the attitude priors" : "",
        result.rotations.size(), kept, report_->rotation_rms_residual_deg,
        result.relative_sigma_deg, ra.reference_weight, result.dropped.size(),
        result.dropped_bridges.size(), result.rounds, result.time_s));
    kept_edges_.clear();
    for (size_t e = 0; e < relative.size(); ++e) {
      if (!dropped.count(e) && !std::isnan(result.residual_deg[e])) {
        kept_edges_.push_back(poses[e].pair);
        kept_pairs_.insert(poses[e].pair);
      }
    }
    return result;
  }

  // The bridges the final averaging dropped, named once (the averaging
  // may run twice).
  void LogDroppedBridges() {
    std::vector<std::string> names;
    for (const GlobalMapperReport::DroppedPair& d : report_->dropped_pairs) {
      if (!d.bridge) continue;
      names.push_back(fmt::format("{} - {} ({:.1f} deg)", d.image1, d.image2,
                                  d.residual_deg));
    }
    if (names.empty()) return;
    Log(fmt::format("bridges dropped: {}", JoinFirst(names, 5)));
  }

  // Attitude priors the final averaging did not use, listed and warned
  // about.
  void ReportRejectedPriors(const RotationAveragingResult& result) {
    std::vector<std::string> names;
    for (const auto& [id, deg] : result.rejected_priors) {
      const std::string& name = input_.scene.images.at(id).name;
      report_->rejected_attitude_priors.push_back({name, deg});
      rejected_priors_.insert(id);
      names.push_back(fmt::format("{} ({:.1f} deg)", name, deg));
    }
    if (result.rejected_priors.empty()) return;
    const size_t n = result.rejected_priors.size();
    const std::string line = fmt::format(
        "the attitude priors of {} image{} disagree with the relative "
        "rotations by more than {:.0f} deg, not used: {}",
        n, n == 1 ? "" : "s", options_.rotation_averaging.max_prior_error_deg,
        JoinFirst(names, 5));
    spdlog::warn("map: {}", line);
    summary_->log.push_back(line);
  }

  // The connected components of the kept relative rotations, largest first.
  std::vector<std::vector<int64_t>> Components(
      const RotationAveragingResult& rotations) {
    std::vector<int64_t> ids;
    std::map<int64_t, uint32_t> index;
    for (const auto& [id, q] : rotations.rotations) {
      index[id] = static_cast<uint32_t>(ids.size());
      ids.push_back(id);
    }
    UnionFind sets(ids.size());
    for (const size_t p : kept_edges_) {
      const VerifiedPair& pair = input_.pairs[p];
      sets.Union(index.at(pair.image_id1), index.at(pair.image_id2));
    }
    std::map<uint32_t, std::vector<int64_t>> by_root;
    for (size_t i = 0; i < ids.size(); ++i) {
      by_root[sets.Find(static_cast<uint32_t>(i))].push_back(ids[i]);
    }
    std::vector<std::vector<int64_t>> components;
    for (auto& [root, members] : by_root) components.push_back(members);
    std::stable_sort(
        components.begin(), components.end(),
        [](const auto& a, const auto& b) { return a.size() > b.size(); });
    report_->components = components.size();
    return components;
  }

  // With attitude priors every component's rotations are in the world
  // frame, and the GNSS puts their centres there too: one model of them
  // all, joined by the tracks (which the dropped pairs' matches still
  // join). An image whose relative rotations were all dropped starts from
  // its attitude prior (its 2D-3D correspondences pose it later when its
  // rays fit nothing). Returns the images of the model.
  std::vector<int64_t> OneFrame(
      const std::vector<std::vector<int64_t>>& components,
      RotationAveragingResult* rotations) {
    LogSmallComponents(components);
    std::set<int64_t> with_pair;
    for (const VerifiedPair& p : input_.pairs) {
      with_pair.insert({p.image_id1, p.image_id2});
    }
    size_t from_prior = 0;
    for (const int64_t id : with_pair) {
      const SfmImage& image = input_.scene.images.at(id);
      if (rotations->rotations.count(id) || !image.prior_rotation ||
          rejected_priors_.count(id)) {
        continue;
      }
      rotations->rotations[id] = *image.prior_rotation;
      ++from_prior;
    }
    std::vector<int64_t> ids;
    for (const auto& [id, q] : rotations->rotations) ids.push_back(id);
    if (report_->components > 1 || from_prior > 0) {
      Log(
          fmt::format("{} view-graph components in one frame, {} images "
                      "placed by their attitude prior alone",
                      report_->components, from_prior));
    }
    report_->images_from_prior = from_prior;
    return ids;
  }

  // The components beside the largest, each with its first images.
  void LogSmallComponents(const std::vector<std::vector<int64_t>>& components) {
    for (size_t c = 1; c < components.size() && c <= 10; ++c) {
      std::vector<std::string> names;
      for (const int64_t id : components[c]) {
        names.push_back(input_.scene.images.at(id).name);
      }
      Log(fmt::format("view-graph component {} of {} images: {}", c + 1,
                      components[c].size(), JoinFirst(names, 6)));
    }
  }

  // Steps 3-5 for one component; none when the component cannot be put in
  // the GNSS frame (its images are reported).
  std::optional<Reconstruction> BuildModel(
      const std::vector<int64_t>& component, const std::vector<PairPose>& poses,
      const RotationAveragingResult& rotations) {
    std::map<int64_t, Eigen::Quaterniond> cam_from_world;
    for (const int64_t id : component) {
      cam_from_world[id] = rotations.rotations.at(id);
    }
    std::vector<const SfmImage*> images;
    for (const int64_t id : component) {
      images.push_back(&input_.scene.images.at(id));
    }
    const std::string why =
        WhyPriorsFixNoScale(images, options_.min_gnss_spread_sigmas);
    if (!why.empty()) {
      for (const int64_t id : component) {
        Unregister(id, fmt::format("in a view-graph component of {} images: "
                                   "{} (the global mapper positions by them; "
                                   "--mapper incremental maps without)",
                                   component.size(), why));
      }
      return std::nullopt;
    }
    // The GNSS centres seed the positions only with the rotations in their
    // frame: the attitude priors', or turned into it.
    if (!rotations.used_priors && !TurnIntoGnssFrame(poses, &cam_from_world)) {
      for (const int64_t id : component) {
        Unregister(id,
                   "no attitude priors, and too few relative translations "
                   "with GNSS baselines to turn the rotations into the GNSS "
                   "frame");
      }
      return std::nullopt;
    }
    Reconstruction rec = input_.scene;
    for (const int64_t id : component) {
      SfmImage& image = rec.images.at(id);
      image.registered = true;
      image.cam_from_world.rotation = cam_from_world.at(id);
    }
    Timer tp;
    GlobalPositioningOptions gp = options_.positioning;
    gp.num_threads = options_.num_threads;
    const GlobalPositioningSummary positioning =
        EstimateGlobalPositions(gp, input_.tracks, component, &rec);
    report_->positioning_s += tp.ElapsedSeconds();
    if (first_model_) report_->positioning = positioning;
    Log(fmt::format(
        "global positioning from the GNSS priors: {} images, {} "
        "tracks, {} rays, {:.3f} -> {:.3f} deg RMS, {} iterations, "
        "{:.2f} s",
        positioning.images, positioning.tracks, positioning.observations,
        positioning.initial_rms_deg, positioning.final_rms_deg,
        positioning.iterations, positioning.time_s));
    track_point_.assign(input_.tracks.tracks.size(), -1);
    TriangulationOptions first = options_.triangulation;
    first.max_error_px = options_.first_triangulation_max_error_px;
    if (options_.coarse_tracks_per_image > 0) {
      const std::vector<int32_t> coarse = SelectLongTracks(
          input_.tracks, component, 3, options_.coarse_tracks_per_image);
      Triangulate(&rec, first, options_.first_triangulation_max_error_px,
                  &coarse, "coarse");
      AdjustInRounds(&rec, options_.ba_rounds, &coarse);
      // Images whose rotation was wrong, posed again before the full
      // adjustment refines them with the rest.
      ReregisterWeakImages(&rec, &coarse);
      first = options_.triangulation;  // the cameras are adjusted now
    }
    Triangulate(&rec, first, first.max_error_px, nullptr, "all");
    // The coarse tracks are too few to show every wrong pose; all of them
    // do. Posed again now, those images join the full rounds instead of
    // costing one more.
    ReregisterWeakImages(&rec, nullptr);
    // Two rounds at least: a first full round can stop at the cost's
    // tolerance with the poses still moving.
    AdjustInRounds(&rec, options_.ba_rounds, nullptr, /*min_rounds=*/2);
    if (ReregisterWeakImages(&rec, nullptr) > 0) {
      AdjustInRounds(&rec, 1, nullptr, 1);
    }
    DropWeakImages(&rec);
    first_model_ = false;
    return rec;
  }

  // Without attitude priors: the component's rotations turned into the
  // GNSS frame by its kept relative translations.
  bool TurnIntoGnssFrame(const std::vector<PairPose>& poses,
                         std::map<int64_t, Eigen::Quaterniond>* rotations) {
    std::vector<const PairPose*> kept;
    for (const PairPose& p : poses) {
      if (kept_pairs_.count(p.pair) &&
          rotations->count(input_.pairs[p.pair].image_id1)) {
        kept.push_back(&p);
      }
    }
    size_t used = 0;
    double rms_deg = 0;
    if (!AlignRotationsToGnss(input_.scene, kept, input_.pairs, rotations,
                              &used, &rms_deg)) {
      return false;
    }
    Log(
        fmt::format("rotations turned into the GNSS frame by {} relative "
                    "translations ({:.2f} deg RMS)",
                    used, rms_deg));
    if (first_model_) {
      report_->frame_pairs = used;
      report_->frame_rms_deg = rms_deg;
    }
    return true;
  }

  // Points for the tracks without one, observations added to those with
  // (of `subset` only, when given). The new points are triangulated in
  // parallel (tracks share no feature), added one by one.
  size_t Retriangulate(Reconstruction* rec, const TriangulationOptions& options,
                       double max_error_px,
                       const std::vector<int32_t>* subset = nullptr) {
    std::vector<int32_t> fresh;
    auto one = [&](int32_t t) {
      const auto& track = input_.tracks.tracks[t];
      const size_t min_length = min_track_length_[t];
      if (track_point_[t] < 0) {
        if (track.size() >= min_length) fresh.push_back(t);
        return;
      }
      TriangulateOrExtendTrack(rec, track, track_point_[t], max_error_px,
                               min_length, options);
    };
    if (subset) {
      for (const int32_t t : *subset) one(t);
    } else {
      for (size_t t = 0; t < input_.tracks.tracks.size(); ++t) {
        one(static_cast<int32_t>(t));
      }
    }
    std::vector<std::optional<TriangulatedTrack>> made(fresh.size());
    const Reconstruction& model = *rec;
    ParallelFor(
        fresh.size(), ResolveNumThreads(options_.num_threads),
        [&](size_t begin, size_t end) {
          for (size_t i = begin; i < end; ++i) {
            std::vector<TrackElement> free;
            for (const TrackElement& e : input_.tracks.tracks[fresh[i]]) {
              const SfmImage& image = model.images.at(e.image_id);
              if (image.registered && image.point3D_ids[e.point2D_idx] < 0) {
                free.push_back(e);
              }
            }
            if (free.size() >= 2) {
              made[i] = TriangulateTrack(model, free, options);
            }
          }
        });
    size_t created = 0;
    for (size_t i = 0; i < fresh.size(); ++i) {
      if (!made[i]) continue;
      track_point_[fresh[i]] = rec->AddPoint(made[i]->xyz, made[i]->inliers);
      ++created;
    }
    return created;
  }

  // Per track the fewest registered images its point needs: tracks of two
  // images get one only without ignore_two_view_tracks or with an image of
  // low overlap (fewer than two_view_tracks_below_multiview longer tracks).
  void SetMinTrackLengths() {
    const auto& tracks = input_.tracks.tracks;
    min_track_length_.assign(tracks.size(), 2);
    if (!options_.ignore_two_view_tracks) return;
    std::map<int64_t, int> multiview;
    for (const auto& track : tracks) {
      if (track.size() < 3) continue;
      for (const TrackElement& e : track) ++multiview[e.image_id];
    }
    for (size_t t = 0; t < tracks.size(); ++t) {
      const bool low_overlap = std::any_of(
          tracks[t].begin(), tracks[t].end(), [&](const TrackElement& e) {
            return multiview[e.image_id] <
                   options_.two_view_tracks_below_multiview;
          });
      if (!low_overlap) min_track_length_[t] = 3;
    }
  }

  // Retriangulate, timed and logged.
  void Triangulate(Reconstruction* rec, const TriangulationOptions& options,
                   double max_error_px, const std::vector<int32_t>* subset,
                   const char* what) {
    Timer timer;
    const size_t created = Retriangulate(rec, options, max_error_px, subset);
    report_->triangulation_s += timer.ElapsedSeconds();
    Log(fmt::format("{} points triangulated ({} tracks{})", created, what,
                    subset ? fmt::format(", {}", subset->size()) : ""));
  }

  // Forgets points that filtering deleted.
  void SyncTrackPoints(const Reconstruction& rec) {
    for (int64_t& pid : track_point_) {
      if (pid >= 0 && !rec.points().count(pid)) pid = -1;
    }
  }

  // Rounds of adjustment, filtering and retriangulation (of `subset` only,
  // when given) until fewer than 0.1 % of the observations change (after
  // min_rounds at least).
  void AdjustInRounds(Reconstruction* rec, int rounds,
                      const std::vector<int32_t>* subset, int min_rounds = 1) {
    Timer timer;
    for (int round = 0; round < rounds; ++round) {
      BundleAdjustmentConfig config;
      const std::vector<int64_t> ids = rec->RegisteredImageIds();
      config.variable_images.insert(ids.begin(), ids.end());
      config.refine_intrinsics = true;
      BundleAdjustmentOptions ba = options_.ba;
      ba.max_num_iterations = options_.ba_max_iterations;
      ba.use_position_priors = true;  // the gauge
      ba.num_threads = options_.num_threads;
      const BundleAdjustmentSummary s = BundleAdjustWithSelfCalibration(
          options_.calibration, ba, config, rec, &summary_->calibration);
      ++summary_->global_ba_runs;
      ++report_->ba_rounds;
      summary_->global_ba_times += s.times;
      const size_t before = rec->NumObservations();
      auto [removed, created] = FilterAndRetriangulate(rec, subset);
      // On the state the round hands on: images can become strained by
      // the round's filtering, not before it.
      if (!subset && AdjustStrained(rec) > 0) {
        const auto [removed_after, created_after] =
            FilterAndRetriangulate(rec, subset);
        removed += removed_after;
        created += created_after;
      }
      Log(
          fmt::format("global BA round {}{} {}; {} observations filtered, {} "
                      "points retriangulated",
                      round + 1, subset ? " (coarse)" : "", s.BriefReport(),
                      removed, created));
      const double change =
          before ? static_cast<double>(removed + created) / before : 0.0;
      if (change < 0.001 && round + 1 >= min_rounds) break;
    }
    report_->ba_s += timer.ElapsedSeconds();
  }

  // Observations beyond the filter's bounds out, then the tracks
  // retriangulated (of `subset` only, when given): how many observations
  // went, how many points came.
  std::pair<size_t, size_t> FilterAndRetriangulate(
      Reconstruction* rec, const std::vector<int32_t>* subset) {
    const size_t removed = rec->FilterPoints(options_.filter_max_error_px,
                                             options_.filter_min_tri_angle_deg);
    SyncTrackPoints(*rec);
    const size_t created = Retriangulate(rec, options_.triangulation,
                                         options_.filter_max_error_px, subset);
    return {removed, created};
  }

  // The images a full round left strained, adjusted again with their
  // neighbours (sfm/global/strained_images.h); returns how many were.
  size_t AdjustStrained(Reconstruction* rec) {
    if (!options_.adjust_strained_images) return 0;
    StrainedImagesOptions strained = options_.strained;
    strained.ba = options_.ba;
    strained.ba.max_num_iterations = options_.ba_max_iterations;
    strained.ba.use_position_priors = true;
    strained.ba.num_threads = options_.num_threads;
    const StrainedImagesResult r = AdjustStrainedImages(strained, rec);
    if (r.strained.empty()) return 0;
    ++summary_->global_ba_runs;
    summary_->global_ba_times += r.ba.times;
    report_->images_strained += r.strained.size();
    report_->strained_neighbours += r.neighbours.size();
    std::vector<std::string> names;
    for (const int64_t id : r.strained)
      names.push_back(rec->images.at(id).name);
    Log(fmt::format(
        "{} strained images (RMSE above {:.3f} px, {}x the median image's) "
        "adjusted with {} neighbours, the rest held: {}; {}",
        r.strained.size(), r.bound_px, options_.strained.rmse_ratio,
        r.neighbours.size(), r.ba.BriefReport(), JoinFirst(names, 6)));
    return r.strained.size();
  }

  // The observations of a registered image taken out (its points keep the
  // others'; one left with fewer than two goes).
  void DeleteObservations(Reconstruction* rec, int64_t id) {
    SfmImage& image = rec->images.at(id);
    for (size_t i = 0; i < image.point3D_ids.size(); ++i) {
      const int64_t pid = image.point3D_ids[i];
      if (pid >= 0) rec->DeleteObservation(pid, {id, static_cast<uint32_t>(i)});
    }
  }

  // Images whose rays fit few of their tracks' points (fewer than
  // min_image_observations, or under half of the features whose track has
  // a point: a wrong rotation, a weakly connected image) posed again from
  // those 2D-3D correspondences, when that pose explains clearly more of
  // them, then adjusted with their points (the tracks of `subset` only
  // retriangulated, when given); returns how many were.
  size_t ReregisterWeakImages(Reconstruction* rec,
                              const std::vector<int32_t>* subset) {
    size_t done = 0;
    std::vector<int64_t> posed;
    for (const int64_t id : rec->RegisteredImageIds()) {
      SfmImage& image = rec->images.at(id);
      std::vector<Eigen::Vector2d> pixels;
      std::vector<Eigen::Vector3d> points;
      std::vector<std::pair<uint32_t, int64_t>> features;
      const auto& tracks = input_.tracks.feature_track.at(id);
      for (uint32_t i = 0; i < tracks.size(); ++i) {
        const int64_t pid = tracks[i] >= 0 ? track_point_[tracks[i]] : -1;
        if (pid < 0) continue;
        pixels.push_back(image.points2D[i]);
        points.push_back(rec->point(pid).xyz);
        features.push_back({i, pid});
      }
      const size_t observed = image.NumPoints3D();
      const bool few =
          observed < static_cast<size_t>(options_.min_image_observations);
      if (!few && 2 * observed >= features.size()) continue;
      size_t inliers = 0;
      const std::optional<Rigid3d> pose = EstimateAbsolutePose(
          rec->cameras.at(image.camera_id).intrinsics, pixels, points,
          options_.abs_pose_max_error_px,
          static_cast<size_t>(options_.abs_pose_min_num_inliers), &inliers);
      if (!pose || (!few && 5 * inliers < 6 * observed)) continue;
      DeleteObservations(rec, id);
      image.cam_from_world = *pose;
      for (const auto& [feature, pid] : features) {
        const TrackElement e{id, feature};
        if (rec->points().count(pid) && image.point3D_ids[feature] < 0 &&
            rec->ReprojectionError(rec->point(pid).xyz, e) <=
                options_.abs_pose_max_error_px) {
          rec->AddObservation(pid, e);
        }
      }
      SyncTrackPoints(*rec);
      Log(fmt::format(
          "{} posed again from its 2D-3D correspondences: {} "
          "observations (before {} of {})",
          image.name, image.NumPoints3D(), observed, features.size()));
      posed.push_back(id);
      reposed_.insert(id);
      ++done;
    }
    report_->images_reregistered += done;
    if (done == 0) return 0;
    Retriangulate(rec, options_.triangulation, options_.filter_max_error_px,
                  subset);
    // Those images and their points adjusted, the rest held.
    Timer timer;
    BundleAdjustmentConfig config;
    for (const int64_t id : posed) config.variable_images.insert(id);
    BundleAdjustmentOptions ba = options_.ba;
    ba.max_num_iterations = options_.ba_max_iterations;
    ba.use_position_priors = true;
    ba.num_threads = options_.num_threads;
    const BundleAdjustmentSummary s = BundleAdjust(ba, config, rec);
    rec->FilterPoints(options_.filter_max_error_px,
                      options_.filter_min_tri_angle_deg);
    SyncTrackPoints(*rec);
    Log(fmt::format("BA of the images posed again: {}", s.BriefReport()));
    report_->ba_s += timer.ElapsedSeconds();
    return done;
  }

  // Images left with too few observations leave the model (and their
  // observations with them).
  void DropWeakImages(Reconstruction* rec) {
    for (const int64_t id : rec->RegisteredImageIds()) {
      SfmImage& image = rec->images.at(id);
      const size_t n = image.NumPoints3D();
      if (n >= static_cast<size_t>(options_.min_image_observations)) continue;
      DeleteObservations(rec, id);
      image.registered = false;
      Unregister(id, fmt::format("only {} observations after the global "
                                 "adjustments ({} needed)",
                                 n, options_.min_image_observations));
    }
    SyncTrackPoints(*rec);
  }

  // Why each image outside the models is outside (unless said already).
  void ReportUnplaced(const std::vector<Reconstruction>& models,
                      const std::vector<PairPose>& poses) {
    std::set<int64_t> in_model, with_pair, with_pose, with_kept;
    for (const Reconstruction& m : models) {
      for (const int64_t id : m.RegisteredImageIds()) in_model.insert(id);
    }
    for (const VerifiedPair& p : input_.pairs) {
      with_pair.insert({p.image_id1, p.image_id2});
    }
    for (const PairPose& p : poses) {
      with_pose.insert(
          {input_.pairs[p.pair].image_id1, input_.pairs[p.pair].image_id2});
    }
    for (const size_t p : kept_edges_) {
      with_kept.insert({input_.pairs[p].image_id1, input_.pairs[p].image_id2});
    }
    for (const auto& [id, image] : input_.scene.images) {
      if (in_model.count(id) || summary_->unregistered.count(image.name)) {
        continue;
      }
      Unregister(id, !with_pair.count(id) ? "no verified pair"
                     : !with_pose.count(id)
                         ? "no relative pose (too few inliers of an essential "
                           "matrix in its pairs)"
                     : !with_kept.count(id)
                         ? "its relative rotations disagree with the averaged "
                           "rotations (all dropped)"
                         : "not in a model");
    }
  }

  const MapperInput& input_;
  const GlobalMapperOptions& options_;
  MapperSummary* summary_;
  GlobalMapperReport* report_;
  std::vector<size_t> kept_edges_;     // pair indices
  std::set<size_t> kept_pairs_;        // the same as a set
  std::vector<int64_t> track_point_;   // per track its point, or -1
  std::set<int64_t> rejected_priors_;  // attitude priors not used
  std::set<int64_t> reposed_;          // posed again from 2D-3D correspondences
  std::vector<uint8_t> min_track_length_;  // SetMinTrackLengths
  bool first_model_ = true;
};

}  // namespace

void GlobalMapperOptions::Check() const {
  rotation_averaging.Check();
  positioning.Check();
  triangulation.Check();
  ba.Check();
  calibration.Check();
  relative_pose.Check();
  if (adjust_strained_images) strained.Check();
  if (!(min_gnss_spread_sigmas >= 0)) {
    throw std::invalid_argument(
        "global mapper: min_gnss_spread_sigmas must be >= 0");
  }
  if (!(first_triangulation_max_error_px > 0) || !(filter_max_error_px > 0) ||
      !(filter_min_tri_angle_deg >= 0 && filter_min_tri_angle_deg < 90)) {
    throw std::invalid_argument(
        "global mapper: error bounds must be > 0 and the angle in [0, 90)");
  }
  if (!(abs_pose_max_error_px > 0) || abs_pose_min_num_inliers < 4) {
    throw std::invalid_argument(
        "global mapper: abs_pose_max_error_px > 0 and "
        "abs_pose_min_num_inliers >= 4 needed");
  }
  if (two_view_tracks_below_multiview < 0) {
    throw std::invalid_argument(
        "global mapper: two_view_tracks_below_multiview must be >= 0");
  }
  if (ba_rounds < 1 || ba_max_iterations < 1 || min_image_observations < 0 ||
      min_model_size < 2) {
    throw std::invalid_argument(
        "global mapper: ba_rounds >= 1, ba_max_iterations >= 1, "
        "min_image_observations >= 0 and min_model_size >= 2 needed");
  }
}

std::vector<Reconstruction> RunGlobalMapper(const MapperInput& input,
                                            const GlobalMapperOptions& options,
                                            MapperSummary* summary,
                                            GlobalMapperReport* report) {
  options.Check();
  Timer timer;
  MapperSummary local_summary;
  GlobalMapperReport local_report;
  if (!summary) summary = &local_summary;
  if (!report) report = &local_report;
  GlobalMapper mapper(input, options, summary, report);
  std::vector<Reconstruction> models = mapper.Run();
  summary->init_s = report->relative_pose_s + report->rotation_averaging_s;
  summary->registration_s = report->positioning_s;
  summary->triangulation_s = report->triangulation_s;
  summary->global_ba_s = report->ba_s;
  summary->time_s = timer.ElapsedSeconds();
  return models;
}

}  // namespace obsfm
