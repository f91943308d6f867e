#include "tilam/core/localization/initial_search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "../settings_check.h"
#include "tilam/core/terrain/observability.h"

namespace tilam {
namespace {

using core_detail::requireNonNegative;
using core_detail::requirePositive;

constexpr double kInf = std::numeric_limits<double>::infinity();

// One place's constraint at an offset: residual (pitch, roll) measured - model, its Jacobian d r / d offset and
// its noise (the EKF's plus the measured attitude's covariance).
struct PlaceTerm {
  Eigen::Vector2d residual;
  Eigen::Matrix2d jacobian;
  Eigen::Matrix2d noise;
};

std::optional<PlaceTerm> placeTerm(const InitialSearchPlace& place, const TerrainModel& model,
                                   const Eigen::Vector2d& offset, const EkfSettings& ekf) {
  EkfState s = EkfState::Zero();
  s[kStateX] = place.position_W.x() + offset.x();
  s[kStateY] = place.position_W.y() + offset.y();
  s[kStateZ] = place.position_W.z();
  s[kStateYaw] = place.yaw_rad;
  s[kStatePitch] = place.pitch_rad;
  s[kStateRoll] = place.roll_rad;
  s[kStateScale] = 1.0;
  const std::optional<PoseEkf::TerrainConstraint> c = PoseEkf::terrainConstraint(s, model, ekf);
  if (!c) return std::nullopt;
  return PlaceTerm{c->attitudeResidual(), c->attitudeJacobianXy(), c->attitudeNoise() + place.attitude_covariance};
}

// ln L and, optionally, the Gauss-Newton normal equations (sum J^T S^-1 J, sum J^T S^-1 r) at an offset.
std::optional<double> evaluate(const std::vector<InitialSearchPlace>& places, const TerrainModel& model,
                               const Eigen::Vector2d& offset, const EkfSettings& ekf, Eigen::Matrix2d* information,
                               Eigen::Vector2d* gradient) {
  double log_likelihood = 0.0;
  if (information) information->setZero();
  if (gradient) gradient->setZero();
  for (const InitialSearchPlace& place : places) {
    const std::optional<PlaceTerm> t = placeTerm(place, model, offset, ekf);
    if (!t) return std::nullopt;
    const Eigen::LLT<Eigen::Matrix2d> llt(t->noise);
    if (llt.info() != Eigen::Success) return std::nullopt;
    const Eigen::Vector2d w = llt.solve(t->residual);
    const double log_det = 2.0 * (std::log(llt.matrixL()(0, 0)) + std::log(llt.matrixL()(1, 1)));
    log_likelihood -= 0.5 * (t->residual.dot(w) + log_det);
    if (information) *information += t->jacobian.transpose() * llt.solve(t->jacobian);
    if (gradient) *gradient += t->jacobian.transpose() * w;
  }
  return log_likelihood;
}

std::string metres(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v << " m";
  return s.str();
}

}  // namespace

Status InitialSearchSettings::validate() const {
  TILAM_RETURN_IF_ERROR(requireNonNegative("radius_m", radius_m));
  if (radius_m > kMaxRadiusM)
    return Error("radius_m must be at most " + std::to_string(kMaxRadiusM) + " m, is " + std::to_string(radius_m));
  TILAM_RETURN_IF_ERROR(requirePositive("grid_m", grid_m));
  if (radius_m / grid_m > 1000.0)
    return Error("radius_m / grid_m must be at most 1000 (a grid of at most 2001 x 2001 hypotheses), is " +
                 std::to_string(radius_m / grid_m));
  TILAM_RETURN_IF_ERROR(requirePositive("window_m", window_m));
  if (min_places < 1) return Error("min_places must be >= 1, is " + std::to_string(min_places));
  TILAM_RETURN_IF_ERROR(requirePositive("max_sigma_fraction", max_sigma_fraction));
  TILAM_RETURN_IF_ERROR(requireNonNegative("min_log_likelihood_ratio", min_log_likelihood_ratio));
  if (exclusion_cells < 1) return Error("exclusion_cells must be >= 1, is " + std::to_string(exclusion_cells));
  if (refine_iterations < 0) return Error("refine_iterations must be >= 0, is " + std::to_string(refine_iterations));
  return Status::ok();
}

const char* toString(InitialSearchStatus status) {
  switch (status) {
    case InitialSearchStatus::Accepted:
      return "accepted";
    case InitialSearchStatus::Uninformative:
      return "uninformative";
    case InitialSearchStatus::Ambiguous:
      return "ambiguous";
    case InitialSearchStatus::OnEdge:
      return "on-edge";
    case InitialSearchStatus::NotCovered:
      return "not-covered";
    case InitialSearchStatus::TooFewPlaces:
      return "too-few-places";
    case InitialSearchStatus::NoTerrain:
      return "no-terrain";
    case InitialSearchStatus::NotNeeded:
      return "not-needed";
    case InitialSearchStatus::Confirmed:
      return "confirmed";
  }
  return "?";
}

Status fromString(std::string_view text, InitialSearchStatus& out) {
  for (InitialSearchStatus k :
       {InitialSearchStatus::Accepted, InitialSearchStatus::Uninformative, InitialSearchStatus::Ambiguous,
        InitialSearchStatus::OnEdge, InitialSearchStatus::NotCovered, InitialSearchStatus::TooFewPlaces,
        InitialSearchStatus::NoTerrain, InitialSearchStatus::NotNeeded, InitialSearchStatus::Confirmed}) {
    if (text == toString(k)) {
      out = k;
      return Status::ok();
    }
  }
  return Error("unknown search status '" + std::string(text) + "'");
}

std::optional<double> initialSearchLogLikelihood(const std::vector<InitialSearchPlace>& places,
                                                 const TerrainModel& model, const Eigen::Vector2d& offset_m,
                                                 const EkfSettings& ekf) {
  return evaluate(places, model, offset_m, ekf, nullptr, nullptr);
}

Result<InitialSearchResult> searchInitialOffset(const std::vector<InitialSearchPlace>& places,
                                                const TerrainModel& model, const EkfSettings& ekf,
                                                const InitialSearchSettings& settings, double prior_sigma_m) {
  const auto start = std::chrono::steady_clock::now();
  if (Status s = settings.validate(); !s) return s.error().withContext("initial search");
  if (!settings.enabled()) return Error("initial search: radius_m is 0 (the search is off)");
  if (Status s = ekf.validate(); !s) return s.error().withContext("initial search: ekf");
  if (!(prior_sigma_m > 0.0))
    return Error("initial search: the prior sigma must be > 0 (infinite: unknown), is " +
                 std::to_string(prior_sigma_m));
  for (std::size_t k = 0; k < places.size(); ++k) {
    const InitialSearchPlace& p = places[k];
    if (!p.position_W.allFinite() || !std::isfinite(p.yaw_rad) || !std::isfinite(p.pitch_rad) ||
        !std::isfinite(p.roll_rad) || !p.attitude_covariance.allFinite())
      return Error("initial search: place " + std::to_string(k) + " is not finite");
  }

  InitialSearchResult r;
  r.places = places.size();
  const auto finish = [&](InitialSearchStatus status, std::string reason) {
    r.status = status;
    r.reason = std::move(reason);
    r.search_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  };
  if (static_cast<int>(places.size()) < settings.min_places)
    return finish(InitialSearchStatus::TooFewPlaces, "not converged: " + std::to_string(places.size()) +
                                                         " terrain places in the window, needs " +
                                                         std::to_string(settings.min_places));

  // The grid over the disc: cell (i, j) is the offset grid_m * (i - n, j - n).
  const double g = settings.grid_m;
  const double radius = settings.radius_m;
  const int n = static_cast<int>(std::floor(radius / g + 1e-9));
  const int side = 2 * n + 1;
  const double kOutside = -kInf;  // outside the disc or not covered
  std::vector<double> value(static_cast<std::size_t>(side) * static_cast<std::size_t>(side), kOutside);
  std::vector<char> in_disc(value.size(), 0);
  const auto index = [side](int i, int j) { return static_cast<std::size_t>(j) * side + static_cast<std::size_t>(i); };
  const auto offsetOf = [g, n](int i, int j) { return Eigen::Vector2d(g * (i - n), g * (j - n)); };
  int best_i = -1, best_j = -1;
  double best = -kInf;
  for (int j = 0; j < side; ++j) {
    for (int i = 0; i < side; ++i) {
      const Eigen::Vector2d d = offsetOf(i, j);
      if (d.norm() > radius + 1e-9) continue;
      in_disc[index(i, j)] = 1;
      ++r.hypotheses;
      const std::optional<double> ll = evaluate(places, model, d, ekf, nullptr, nullptr);
      if (!ll) continue;
      ++r.covered;
      value[index(i, j)] = *ll;
      if (*ll > best) {
        best = *ll;
        best_i = i;
        best_j = j;
      }
    }
  }
  if (best_i < 0)
    return finish(InitialSearchStatus::NotCovered,
                  "not converged: no offset within " + metres(radius) + " keeps every place on the terrain model");

  // Gauss-Newton from the best cell, steps of at most one cell, kept within 1.5 cells of it (beyond, the grid
  // would have found a better cell).
  const Eigen::Vector2d d0 = offsetOf(best_i, best_j);
  Eigen::Vector2d d = d0;
  double ll_d = best;
  Eigen::Matrix2d information;
  Eigen::Vector2d gradient;
  for (int it = 0; it < settings.refine_iterations; ++it) {
    if (!evaluate(places, model, d, ekf, &information, &gradient)) break;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(information);
    if (!(eig.eigenvalues()[0] > kNegligibleInformation)) break;
    Eigen::Vector2d step = -information.ldlt().solve(gradient);
    if (step.norm() > g) step *= g / step.norm();
    bool improved = false;
    for (int halving = 0; halving < 4 && !improved; ++halving, step *= 0.5) {
      const Eigen::Vector2d trial = d + step;
      if ((trial - d0).norm() > 1.5 * g || trial.norm() > radius) continue;
      const std::optional<double> ll = evaluate(places, model, trial, ekf, nullptr, nullptr);
      if (ll && *ll > ll_d) {
        d = trial;
        ll_d = *ll;
        improved = true;
      }
    }
    if (!improved || step.norm() < 1e-6) break;
  }
  r.offset_m = d;
  r.best_log_likelihood = ll_d;
  evaluate(places, model, d, ekf, &information, &gradient);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(0.5 * (information + information.transpose()));
  const double smallest = eig.eigenvalues()[0];
  if (smallest > kNegligibleInformation && smallest > 1e-12 * eig.eigenvalues()[1]) {
    r.covariance_m2 = information.inverse();
    r.covariance_m2 = 0.5 * (r.covariance_m2 + r.covariance_m2.transpose());
    r.sigma_m = 1.0 / std::sqrt(smallest);
  } else {
    r.covariance_m2 = Eigen::Matrix2d::Constant(kInf);
    r.sigma_m = kInf;
  }

  // The margin over every hypothesis farther than the exclusion distance, and the separate peaks within it.
  r.exclusion_m = std::max(settings.exclusion_cells * g, 3.0 * r.sigma_m);
  double best_outside = -kInf;
  int other_peaks = 0;
  for (int j = 0; j < side; ++j) {
    for (int i = 0; i < side; ++i) {
      const double v = value[index(i, j)];
      if (v == kOutside || (offsetOf(i, j) - d).norm() <= r.exclusion_m) continue;
      best_outside = std::max(best_outside, v);
      bool local_max = true;
      for (int dj = -1; dj <= 1 && local_max; ++dj)
        for (int di = -1; di <= 1 && local_max; ++di) {
          const int a = i + di, b = j + dj;
          if ((di || dj) && a >= 0 && b >= 0 && a < side && b < side && value[index(a, b)] > v) local_max = false;
        }
      if (local_max && v >= ll_d - settings.min_log_likelihood_ratio) ++other_peaks;
    }
  }
  r.log_likelihood_margin = ll_d - best_outside;  // inf when nothing lies outside
  r.peaks = 1 + other_peaks;

  if (!(r.sigma_m <= settings.max_sigma_fraction * radius))
    return finish(InitialSearchStatus::Uninformative, "not converged: terrain uninformative (flat): 1 sigma " +
                                                          metres(r.sigma_m) + " against a search radius of " +
                                                          metres(radius));
  // On the edge: a neighbour of the best cell is outside the disc or off the model.
  for (int dj = -1; dj <= 1; ++dj)
    for (int di = -1; di <= 1; ++di) {
      const int a = best_i + di, b = best_j + dj;
      const bool inside = a >= 0 && b >= 0 && a < side && b < side && in_disc[index(a, b)];
      if (!inside || value[index(a, b)] == kOutside)
        return finish(InitialSearchStatus::OnEdge, "not converged: the best offset (" + metres(d.norm()) +
                                                       ") lies on the edge of the searched disc or of the model");
    }
  if (r.log_likelihood_margin < settings.min_log_likelihood_ratio) {
    std::ostringstream s;
    s.precision(3);
    if (r.peaks > 1)
      s << "ambiguous: " << r.peaks << " peaks";
    else
      s << "ambiguous: a broad peak";
    s << " (the best beats every offset farther than " << r.exclusion_m << " m by a log-likelihood ratio of "
      << r.log_likelihood_margin << ", needs " << settings.min_log_likelihood_ratio << ")";
    return finish(InitialSearchStatus::Ambiguous, s.str());
  }
  std::ostringstream s;
  s.precision(3);
  if (!(r.sigma_m < prior_sigma_m)) {
    s << "not needed: a clear peak at (" << d.x() << ", " << d.y() << ") m, but its 1 sigma " << r.sigma_m
      << " m is not below the initial position's " << prior_sigma_m << " m";
    return finish(InitialSearchStatus::NotNeeded, s.str());
  }
  s << "accepted: offset (" << d.x() << ", " << d.y() << ") m, 1 sigma " << r.sigma_m << " m, log-likelihood margin "
    << r.log_likelihood_margin;
  return finish(InitialSearchStatus::Accepted, s.str());
}

}  // namespace tilam
