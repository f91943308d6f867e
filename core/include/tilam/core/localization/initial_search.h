#pragma once
// The initial-position search (docs/method.md §Initial-position search): a terrain-referenced batch search
// (TERCOM-style) for a large error of the EKF's initial horizontal position, within a radius of the estimate.
//
// The EKF's terrain constraint is local: linearised about the state's position, it pulls towards the nearest
// place where the model's attitude matches the IMU's and says nothing of a place a metre away that matches
// better (docs/method.md §Observability). An initial error of the order of the terrain's features therefore
// shrinks but does not go. The search looks at every place at once instead. Over the first metres of the first
// interval, the dead-reckoned path (encoders and IMU only, no terrain) gives places p_k with the IMU's heading
// and attitude there, one every terrain_update_spacing_m of travel as the EKF takes its constraints. A
// hypothesis is a common horizontal offset d of that path: the robot was at p_k + d. Its log-likelihood is that
// of the EKF's terrain constraints (PoseEkf::terrainConstraint: rows pitch and roll, noise the model's sigma^2
// plus the EKF's floor) at the offset places, with the measured attitude's own covariance added:
//
//     ln L(d) = -1/2 sum_k [ r_k(d)^T S_k(d)^-1 r_k(d) + ln det S_k(d) ],
//     r_k(d) = (pitch, roll)_k - model(p_k + d, yaw_k),   S_k = R_k(p_k + d) + C_k(attitude)
//
// evaluated on a square grid of spacing grid_m (at most the model's cell) over the disc |d| <= radius_m, then
// refined from the best cell by Gauss-Newton on the same sum; the posterior covariance of d is the inverse of
// sum J_k^T S_k^-1 J_k at the optimum (J_k = dr_k/dd, the EKF's Jacobian columns x, y). The yaw row of the paper
// model (a fit of the planned path's heading, not the terrain) and the height row (the dead-reckoned height is
// blind to the along-track error; §Observability) are left out.
//
// Accepted only when the answer is one: the posterior's largest 1-sigma is at most max_sigma_fraction of the
// radius (else "terrain uninformative (flat)": on a plane or a constant slope the information is zero,
// §Observability), the best hypothesis is not on the disc's edge (the truth may lie outside), and it beats every
// hypothesis farther than max(exclusion_cells grid cells, 3 sigma) from it by a log-likelihood ratio of at least
// min_log_likelihood_ratio (else "ambiguous: N peaks", N counting the separate local maxima within that margin).
// Last, it must know more than the filter already did: an offset whose 1-sigma is not below the prior 1-sigma of
// the initial position (the filter's P0, the largest axis) is "not needed" (a start known to the laser's
// precision gains nothing from a decimetre search). The prior is used for that decision only, not in the
// likelihood: acceptance must be earned by the terrain, not by a tight prior. A declined search changes nothing;
// the caller applies an accepted one.
//
// The likelihood assumes the places' errors independent: the dead-reckoned path's own drift over the window
// and the model's errors correlated over its 2 m fits make it sharper than the truth, which is why the margin is
// a generous factor (100 by default) rather than a significance level.
//
// Thread safety: free functions of immutable inputs.

#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/localization/ekf.h"
#include "tilam/core/result.h"
#include "tilam/core/terrain/terrain_model.h"

namespace tilam {

/// Every knob of the search. radius_m = 0 switches it off (the default).
struct InitialSearchSettings {
  /// Radius of the disc of offsets searched around the initial estimate, metres (`--init-search R`); 0: off.
  double radius_m = 0.0;
  /// Grid spacing of the hypotheses, metres; the pipeline uses at most the model's cell size.
  double grid_m = 0.1;
  /// Travel of the dead-reckoned path the search uses (from the first terrain model on), metres; the search
  /// runs at the end of it or at the next used scan, whichever comes first.
  double window_m = 4.0;
  /// Fewest terrain places (constraints) for a search.
  int min_places = 4;
  /// Accept only when the posterior's largest 1-sigma is at most this fraction of radius_m.
  double max_sigma_fraction = 0.2;
  /// The best hypothesis must beat every one farther than the exclusion distance by this log-likelihood ratio
  /// (ln 100).
  double min_log_likelihood_ratio = 4.605;
  /// The exclusion distance is at least this many grid cells (and at least 3 posterior sigmas).
  int exclusion_cells = 3;
  /// Gauss-Newton iterations of the refinement.
  int refine_iterations = 10;
  /// Largest radius accepted by validate(): a search over kilometres is a typo, not a hypothesis set.
  static constexpr double kMaxRadiusM = 20.0;

  bool enabled() const noexcept { return radius_m > 0.0; }
  /// Ok, or an Error naming the first bad field.
  [[nodiscard]] Status validate() const;
};

/// One place of the dead-reckoned path: where a terrain constraint would be taken, with what the IMU said there.
struct InitialSearchPlace {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  ///< dead-reckoned base position (z used by the paper model)
  double yaw_rad = 0.0;
  double pitch_rad = 0.0;  ///< measured attitude (our convention: positive pitch = nose down)
  double roll_rad = 0.0;
  /// Covariance of the measured (pitch, roll), rad^2; added to the constraint's noise.
  Eigen::Matrix2d attitude_covariance = Eigen::Matrix2d::Zero();
};

/// What the search concluded.
enum class InitialSearchStatus {
  Accepted,       ///< one clear peak: apply offset_m
  Uninformative,  ///< the posterior is too wide: flat terrain or a constant slope
  Ambiguous,      ///< several places match about as well
  OnEdge,         ///< the best hypothesis lies on the disc's edge: the truth may be outside
  NotCovered,     ///< no hypothesis keeps every place on the model
  TooFewPlaces,   ///< the window held fewer than min_places places
  NoTerrain,      ///< the run has no terrain model (method or ablation without the constraint)
  NotNeeded,      ///< a clear peak, but no tighter than the prior of the initial position
  /// Accepted, and the filter's own position already agrees with it (within the Mahalanobis gate of the two
  /// covariances): the filter is left as it is (set by the pipeline, which knows the filter).
  Confirmed,
};
const char* toString(InitialSearchStatus status);  ///< "accepted", "uninformative", ...
/// Parses the names above; the Error says "unknown search status 'TEXT'".
[[nodiscard]] Status fromString(std::string_view text, InitialSearchStatus& out);

/// The outcome of one search.
struct InitialSearchResult {
  InitialSearchStatus status = InitialSearchStatus::TooFewPlaces;
  std::string reason;                                        ///< a sentence for the operator
  Eigen::Vector2d offset_m = Eigen::Vector2d::Zero();        ///< the refined best offset (also when declined)
  Eigen::Matrix2d covariance_m2 = Eigen::Matrix2d::Zero();   ///< its posterior covariance (inf when singular)
  double sigma_m = std::numeric_limits<double>::infinity();  ///< sqrt of the covariance's largest eigenvalue
  double best_log_likelihood = 0.0;
  /// ln L(best) minus the largest ln L farther than the exclusion distance (inf when there is none).
  double log_likelihood_margin = 0.0;
  double exclusion_m = 0.0;    ///< that distance
  int peaks = 0;               ///< local maxima within min_log_likelihood_ratio of the best, the best included
  std::size_t places = 0;      ///< terrain places used
  std::size_t hypotheses = 0;  ///< grid cells evaluated
  std::size_t covered = 0;     ///< of which every place lay on the model
  double search_s = 0.0;       ///< wall clock

  bool accepted() const noexcept { return status == InitialSearchStatus::Accepted; }
};

/// ln L(offset) of the header comment; empty when some place at the offset is not covered by the model.
std::optional<double> initialSearchLogLikelihood(const std::vector<InitialSearchPlace>& places,
                                                 const TerrainModel& model, const Eigen::Vector2d& offset_m,
                                                 const EkfSettings& ekf);

/// The search over the disc of `settings` (settings.radius_m > 0); `prior_sigma_m` is the 1-sigma the initial
/// position had without it (infinite: unknown). Errors: invalid settings or EKF settings, a non-finite place, a
/// prior sigma that is not > 0.
Result<InitialSearchResult> searchInitialOffset(const std::vector<InitialSearchPlace>& places,
                                                const TerrainModel& model, const EkfSettings& ekf,
                                                const InitialSearchSettings& settings,
                                                double prior_sigma_m = std::numeric_limits<double>::infinity());

}  // namespace tilam
