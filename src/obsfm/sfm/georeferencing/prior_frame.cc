#include "obsfm/sfm/georeferencing/prior_frame.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "obsfm/sfm/georeferencing/georeference.h"
#include "obsfm/util/median.h"

namespace obsfm {

void PriorFrameOptions::Check() const {
  if (min_images < 2 || !(min_spread_sigmas >= 0) ||
      !(min_cross_spread_sigmas >= 0) || !(max_center_sigmas > 0) ||
      !(max_rotation_deg > 0)) {
    throw std::invalid_argument(
        "PriorFrameOptions: min_images must be >= 2, the sigmas >= 0 and "
        "the bounds > 0");
  }
}

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

struct TiedImage {
  Eigen::Vector3d center;  // model frame
  Eigen::Vector3d prior;   // priors' frame
  double sigma = 0;        // norm of the prior's sigmas
  // prior_from_model from this image's attitude prior, when it has one.
  std::optional<Eigen::Quaterniond> rotation;
};

std::vector<TiedImage> RegisteredWithPriors(const Reconstruction& rec) {
  std::vector<TiedImage> out;
  for (const auto& [id, image] : rec.images) {
    if (!image.registered || !image.prior_center) continue;
    TiedImage t{image.Center(), *image.prior_center, image.prior_sigma.norm(),
                std::nullopt};
    if (image.prior_rotation) {
      t.rotation =
          (image.prior_rotation->conjugate() * image.cam_from_world.rotation)
              .normalized();
    }
    out.push_back(t);
  }
  return out;
}

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * kRadToDeg;
}

// The robust mean of the rotations: the one closest (median angle) to the
// others among up to 64 evenly spaced candidates, then the mean of those
// within max_deg of it. Empty when fewer than two agree.
std::optional<Eigen::Quaterniond> RobustMeanRotation(
    const std::vector<Eigen::Quaterniond>& rotations, double max_deg,
    double* rms_deg) {
  const size_t n = rotations.size();
  const size_t step = std::max<size_t>(1, n / 64);
  double best = std::numeric_limits<double>::infinity();
  Eigen::Quaterniond medoid = rotations[0];
  for (size_t c = 0; c < n; c += step) {
    std::vector<double> angles;
    for (const auto& r : rotations) angles.push_back(AngleDeg(r, rotations[c]));
    const double m = Median(angles);
    if (m < best) best = m, medoid = rotations[c];
  }
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  size_t used = 0;
  for (const auto& r : rotations) {
    if (AngleDeg(r, medoid) > max_deg) continue;
    const double sign = r.coeffs().dot(medoid.coeffs()) < 0 ? -1 : 1;
    sum += sign * r.coeffs();
    ++used;
  }
  if (used < 2) return std::nullopt;
  Eigen::Quaterniond mean;
  mean.coeffs() = sum.normalized();
  double sq = 0;
  size_t k = 0;
  for (const auto& r : rotations) {
    const double a = AngleDeg(r, mean);
    if (a <= max_deg) sq += a * a, ++k;
  }
  *rms_deg = std::sqrt(sq / std::max<size_t>(k, 1));
  return mean;
}

std::vector<bool> Inliers(const std::vector<TiedImage>& images,
                          const Sim3d& sim, double max_sigmas) {
  std::vector<bool> in(images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    const double e = (sim * images[i].center - images[i].prior).norm();
    in[i] = e <= max_sigmas * images[i].sigma;
  }
  return in;
}

// Scale and shift for a known rotation: least squares over the inliers.
bool FitScaleAndShift(const std::vector<TiedImage>& images,
                      const std::vector<bool>& in, Sim3d* sim) {
  Eigen::Vector3d cm = Eigen::Vector3d::Zero(), pm = Eigen::Vector3d::Zero();
  size_t n = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    if (!in[i]) continue;
    cm += images[i].center, pm += images[i].prior, ++n;
  }
  if (n < 2) return false;
  cm /= n, pm /= n;
  double num = 0, den = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    if (!in[i]) continue;
    const Eigen::Vector3d c = sim->rotation * (images[i].center - cm);
    num += c.dot(images[i].prior - pm);
    den += c.squaredNorm();
  }
  if (!(den > 0) || !(num > 0)) return false;
  sim->scale = num / den;
  sim->translation = pm - sim->scale * (sim->rotation * cm);
  return true;
}

// A start robust to a few wrong priors: the median ratio of the priors'
// and the centres' distances from their coordinate-wise medians, then the
// median shift.
bool RobustScaleAndShift(const std::vector<TiedImage>& images, Sim3d* sim) {
  std::vector<double> cx[3], px[3];
  for (const TiedImage& t : images) {
    for (int k = 0; k < 3; ++k) {
      cx[k].push_back(t.center[k]);
      px[k].push_back(t.prior[k]);
    }
  }
  Eigen::Vector3d cmed, pmed;
  for (int k = 0; k < 3; ++k) cmed[k] = Median(cx[k]), pmed[k] = Median(px[k]);
  std::vector<double> ratios;
  for (const TiedImage& t : images) {
    const double dc = (t.center - cmed).norm(), dp = (t.prior - pmed).norm();
    if (dp > t.sigma && dc > 0) ratios.push_back(dp / dc);
  }
  if (ratios.empty()) return false;
  sim->scale = Median(ratios);
  std::vector<double> shift[3];
  for (const TiedImage& t : images) {
    const Eigen::Vector3d s = t.prior - sim->scale * (sim->rotation * t.center);
    for (int k = 0; k < 3; ++k) shift[k].push_back(s[k]);
  }
  for (int k = 0; k < 3; ++k) sim->translation[k] = Median(shift[k]);
  return true;
}

size_t Count(const std::vector<bool>& in) {
  return static_cast<size_t>(std::count(in.begin(), in.end(), true));
}

// The priors' spread (RMS distance from their centroid) over their RMS
// sigma, and across their main axis, of the inliers.
std::pair<double, double> SpreadInSigmas(const std::vector<TiedImage>& images,
                                         const std::vector<bool>& in) {
  std::vector<Eigen::Vector3d> priors;
  double sigma2 = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    if (!in[i]) continue;
    priors.push_back(images[i].prior);
    sigma2 += images[i].sigma * images[i].sigma;
  }
  const double sigma = std::sqrt(sigma2 / std::max<size_t>(priors.size(), 1));
  if (!(sigma > 0)) return {0, 0};
  const PointSpread s = SpreadOf(priors);
  return {s.rms.norm() / sigma, s.rms[1] / sigma};
}

bool TieFromAttitude(const PriorFrameOptions& options,
                     const std::vector<TiedImage>& images, PriorFrame* frame) {
  std::vector<Eigen::Quaterniond> rotations;
  for (const TiedImage& t : images)
    if (t.rotation) rotations.push_back(*t.rotation);
  if (rotations.size() < 2) return false;
  const auto mean = RobustMeanRotation(rotations, options.max_rotation_deg,
                                       &frame->rotation_rms_deg);
  if (!mean) return false;
  Sim3d sim;
  sim.rotation = *mean;
  if (!RobustScaleAndShift(images, &sim)) return false;
  std::vector<bool> in = Inliers(images, sim, options.max_center_sigmas);
  for (int round = 0; round < 2; ++round) {
    if (!FitScaleAndShift(images, in, &sim)) return false;
    in = Inliers(images, sim, options.max_center_sigmas);
  }
  frame->priors_from_model = sim;
  frame->from_attitude = true;
  frame->inliers = Count(in);
  return true;
}

bool TieFromCenters(const PriorFrameOptions& options,
                    const std::vector<TiedImage>& images, PriorFrame* frame) {
  if (images.size() < static_cast<size_t>(options.min_images) + 2) {
    frame->failure = "too few centres with priors and no attitude priors";
    return false;
  }
  std::vector<bool> in(images.size(), true);
  Sim3d sim;
  for (int round = 0; round < 3; ++round) {
    std::vector<Eigen::Vector3d> src, dst;
    for (size_t i = 0; i < images.size(); ++i) {
      if (in[i])
        src.push_back(images[i].center), dst.push_back(images[i].prior);
    }
    if (src.size() < 3) break;
    sim = EstimateSim3(src, dst);
    in = Inliers(images, sim, options.max_center_sigmas);
  }
  if (SpreadInSigmas(images, in).second < options.min_cross_spread_sigmas) {
    frame->failure =
        "the GNSS priors lie on a line and there are no attitude priors";
    return false;
  }
  frame->priors_from_model = sim;
  frame->inliers = Count(in);
  return true;
}

}  // namespace

PriorFrame TiePriorFrame(const PriorFrameOptions& options,
                         const Reconstruction& reconstruction) {
  options.Check();
  PriorFrame frame;
  const std::vector<TiedImage> images = RegisteredWithPriors(reconstruction);
  frame.images = images.size();
  if (images.size() < static_cast<size_t>(options.min_images)) {
    frame.failure = fmt::format("{} registered images with a GNSS prior (< {})",
                                images.size(), options.min_images);
    return frame;
  }
  if (!TieFromAttitude(options, images, &frame) &&
      !TieFromCenters(options, images, &frame)) {
    if (frame.failure.empty()) frame.failure = "the priors fit no similarity";
    return frame;
  }
  const std::vector<bool> in =
      Inliers(images, frame.priors_from_model, options.max_center_sigmas);
  if (Count(in) < static_cast<size_t>(options.min_images)) {
    frame.failure = fmt::format("{} of {} centres fit their priors", Count(in),
                                images.size());
    return frame;
  }
  if (SpreadInSigmas(images, in).first < options.min_spread_sigmas) {
    frame.failure = "the GNSS priors spread too little to fix a scale";
    return frame;
  }
  double sq = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    if (in[i]) {
      sq += (frame.priors_from_model * images[i].center - images[i].prior)
                .squaredNorm();
    }
  }
  frame.inliers = Count(in);
  frame.center_rmse_m = std::sqrt(sq / frame.inliers);
  frame.ok = true;
  return frame;
}

PriorAgreement AgreementWithPriors(const PriorFrame& frame,
                                   const SfmImage& image,
                                   const Rigid3d& cam_from_model) {
  PriorAgreement a;
  const Sim3d& sim = frame.priors_from_model;
  if (image.prior_center) {
    const Eigen::Vector3d center =
        -(cam_from_model.rotation.conjugate() * cam_from_model.translation);
    a.center_error_m = (sim * center - *image.prior_center).norm();
    const double sigma =
        std::hypot(image.prior_sigma.norm(), frame.center_rmse_m);
    a.center_sigmas = sigma > 0 ? a.center_error_m / sigma
                                : std::numeric_limits<double>::infinity();
  }
  if (image.prior_rotation) {
    const Eigen::Quaterniond cam_from_priors =
        cam_from_model.rotation * sim.rotation.conjugate();
    a.rotation_error_deg = AngleDeg(cam_from_priors, *image.prior_rotation);
  }
  return a;
}

Rigid3d PoseFromPriors(const PriorFrame& frame, const SfmImage& image) {
  const Sim3d& sim = frame.priors_from_model;
  Rigid3d pose;
  pose.rotation = (*image.prior_rotation * sim.rotation).normalized();
  const Eigen::Vector3d center = sim.rotation.conjugate() *
                                 (*image.prior_center - sim.translation) /
                                 sim.scale;
  pose.translation = -(pose.rotation * center);
  return pose;
}

}  // namespace obsfm
