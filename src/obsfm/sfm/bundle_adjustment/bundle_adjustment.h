#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// Bundle adjustment of Eq. 9 (reprojection error with a robust loss) with
// Ceres; beyond the paper, GNSS camera-centre priors as weighted residuals.
struct BundleAdjustmentOptions {
  double loss_scale_px = 1.0;  // soft-L1 loss: quadratic below, linear above
  // Self-calibration: one intrinsics block per camera, shared by its images;
  // any subset can be fixed.
  bool refine_focal = true;
  bool refine_principal_point = false;
  bool refine_radial = true;  // k1, k2
  bool refine_k3 = false;
  bool refine_tangential = false;  // p1, p2
  // Beyond COLMAP: a known focal prior (rig file, EXIF) is a soft
  // constraint with this relative standard deviation (0: none). Over a flat,
  // nadir block focal length and height trade off freely and BA drifts (on
  // the Brighton images COLMAP's focal moves 25 % off); obliques and relief
  // still override it.
  double focal_prior_sigma = 0.05;
  // A known distortion (a rig file's calibration) is a soft constraint too:
  // the radial displacement's change at four radii out to the image corner,
  // with this standard deviation in pixels (0: none). Distortion and focal
  // length trade off along a valley a weak block cannot see across.
  double distortion_prior_sigma_px = 1.0;
  // Camera centres pulled to their GNSS priors (sigma from the POS file);
  // the model must be in the priors' frame (see georeference.h).
  bool use_position_priors = false;
  double prior_loss_scale = 3.0;  // Huber, in sigmas
  // Beyond the paper: the images of one exposure share one rig pose
  // (SfmImage::exposure; cam_from_rig of the reconstruction, estimated from
  // the images by EstimateCamFromRig), cam_from_rig fixed or refined.
  bool rig_constraints = false;
  bool refine_cam_from_rig = false;
  // Rolling shutter (cameras with a readout time): each image's velocities
  // are refined. Its turn rate is pulled to zero with these standard
  // deviations: about the image's x and y axes (a nadir camera's pitch and
  // roll, which turbulence drives and the rows' shift shows), and about its
  // optical axis (a nadir camera's yaw, which a strip holds): a turn about
  // the axis bends the rows as the lens and the image's shear do, and a
  // loose prior there lets it take up pose and calibration error.
  double turn_rate_sigma_deg_s = 15.0;
  double axial_turn_rate_sigma_deg_s = 5.0;
  // Without a GNSS track velocity the linear velocity is pulled to zero
  // with this standard deviation of the displacement it causes over the
  // readout at the image's median depth (pixels).
  double motion_prior_sigma_px = 10.0;
  // In the GNSS frame (use_position_priors: metres), velocities above these
  // are held at zero (BundleAdjustmentSummary::motion_held): faster than
  // mapping flights go, they are error taken up by a weak image.
  double max_speed_m_s = 30.0;
  double max_turn_rate_deg_s = 60.0;
  // ... and for an image with a GNSS track velocity
  // (SfmImage::track_velocity), one further than this from it: held at it.
  // In that frame the track's velocity is also the linear velocity's
  // start and what its prior pulls to, with this standard deviation (m/s:
  // a receiver's drift is slow, so the difference of two fixes seconds
  // apart is good to a fraction of its position sigma a second).
  double max_speed_off_track_m_s = 5.0;
  double track_velocity_sigma_m_s = 1.0;
  // The velocities are refined once the model holds this many registered
  // images; below, they stay as they are: a pair's geometry cannot tell a
  // turn during the readout from a wrong relative pose, and with the
  // velocities free a wrong twin of the initial pair fits as well as the
  // true one.
  int min_images_for_motion = 5;
  int max_num_iterations = 100;
  int num_threads = 0;  // 0: all cores
  // One more thread for every this many residuals, up to num_threads.
  // Ceres on several threads sums in another order each run (and on two
  // cores gains nothing at a few hundred images), so below this a run's
  // model is the same bytes every time.
  int min_residuals_per_thread = 2000000;
  // Linear solver by the variable poses: DENSE_SCHUR up to this many,
  // SPARSE_SCHUR up to the next (by default none) or while the points' mean
  // track length is at most max_mean_track_length_sparse, ITERATIVE_SCHUR
  // above (implicit Schur complement, Schur-Jacobi preconditioner). The
  // explicit reduced camera system costs every point its track length
  // squared in block products: where tracks are long the iterative solver
  // reaches the same RMSE in as many iterations at a fraction of the time,
  // where they are short its conjugate gradients take a hundred steps an
  // iteration and the sparse direct solve is several times faster
  // (tools/bench/bench_bundle_adjustment.cc). Dense stays up to a few
  // hundred images, where the direct solve is as fast and exact.
  int max_images_dense = 200;
  int max_images_sparse = 200;
  double max_mean_track_length_sparse = 10.0;

  void Check() const;  // throws std::invalid_argument
};

// A ground control point in an absolute adjustment: its position (refined)
// pulled to the surveyed one with these standard deviations, and its image
// observations (pixels) as reprojection residuals.
struct ControlPointBlock {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3d known = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma = Eigen::Vector3d::Constant(0.02);
  std::vector<std::pair<int64_t, Eigen::Vector2d>> observations;
};

// What a run adjusts: the poses of `variable_images` and every point they
// observe; other images observing those points enter with fixed poses.
// Intrinsics are refined (per the options) only when refine_intrinsics.
struct BundleAdjustmentConfig {
  std::set<int64_t> variable_images;
  std::set<int64_t> constant_images;  // fixed even when listed as variable
  bool refine_intrinsics = false;
  // With refine_intrinsics: cameras held entirely, and cameras whose focal
  // length alone is held (see self_calibration.h).
  std::set<int64_t> constant_cameras;
  std::set<int64_t> focal_held_cameras;
  // Without position priors the gauge (7 DoF) is fixed by holding this
  // image's pose and the largest translation component of the second.
  int64_t gauge_image1 = -1, gauge_image2 = -1;
  // Per point at most this many observations from images whose pose is
  // constant (0: all). A local adjustment's points can be seen by dozens of
  // fixed images on long tracks; a dozen fix a point as well, at a fraction
  // of the residuals (the global adjustments use them all).
  int max_constant_observations_per_point = 0;
  // Points held too (0: none): those with at least this many observations
  // from constant images that are seen by at most one variable image, or
  // (with a focus image) not by the focus image. Rays from that many fixed
  // images fix such a point far better than the images adjusted here, which
  // it still constrains, at one residual an image instead of a dozen. A
  // local adjustment around a new image (the focus) then refines that
  // image's points and the poses around it; the neighbours' other points
  // move in the global adjustments, which refine every point.
  int hold_points_min_constant_observations = 0;
  int64_t focus_image = -1;
  // The summary's RMSEs cost two projections of every observation, which
  // the local adjustments do not need: off, they read 0.
  bool compute_rmse = true;
  // Absolute adjustment with control points (three or more fix the gauge).
  std::vector<ControlPointBlock>* control_points = nullptr;
};

// Where an adjustment's time went: building the problem (ours and Ceres'
// preprocessor), residuals and Jacobians, and the linear solver (Schur
// elimination and factorization or conjugate gradients); summed over runs
// for the mapper's profile.
struct BundleAdjustmentTimes {
  double setup_s = 0, evaluation_s = 0, linear_solver_s = 0;
  // Conjugate gradient steps (a direct solver counts 1 a solve).
  size_t linear_solver_iterations = 0;
  BundleAdjustmentTimes& operator+=(const BundleAdjustmentTimes& other);
  std::string Report() const;
};

struct BundleAdjustmentSummary {
  size_t images = 0, points = 0, residuals = 0;
  double initial_rmse_px = 0, final_rmse_px = 0;
  int iterations = 0;
  double time_s = 0;
  BundleAdjustmentTimes times;
  bool converged = false;
  // Images whose velocities were held at zero (see the options).
  std::vector<int64_t> motion_held;
  std::string BriefReport() const;
};

BundleAdjustmentSummary BundleAdjust(const BundleAdjustmentOptions& options,
                                     const BundleAdjustmentConfig& config,
                                     Reconstruction* reconstruction);

}  // namespace obsfm
