#pragma once
// The statistics of tilam study (header-only: the tests include it). A cell of the study has one value per seed
// for each variant (a run's mean marker error d), or none where the run failed.
//
//   mean, sd      over the seeds where the variant ran; sd is the sample standard deviation (n - 1), nullopt
//                 below two values.
//   paired        TILAM against a baseline over the seeds where both ran: the differences tilam - baseline per
//                 seed, their mean, and the spread = the sample standard deviation of those differences (the
//                 seed-to-seed variation of the comparison itself: the world, the noise and the slip are the
//                 same for both runs of a seed, so the difference cancels what they share). ratio = the mean of
//                 TILAM over the mean of the baseline, both over the paired seeds.
//   verdict       worse beyond the spread: mean difference > spread; better beyond the spread: mean difference
//                 < -spread; neither when the spread is unknown (fewer than two paired seeds).

#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

namespace tilam::cli::study {

struct Summary {
  std::size_t n = 0;
  std::optional<double> mean;
  std::optional<double> sd;
};

inline Summary summarize(const std::vector<std::optional<double>>& values) {
  Summary s;
  double sum = 0.0;
  for (const auto& v : values)
    if (v) sum += *v, ++s.n;
  if (s.n == 0) return s;
  s.mean = sum / static_cast<double>(s.n);
  if (s.n >= 2) {
    double ss = 0.0;
    for (const auto& v : values)
      if (v) ss += (*v - *s.mean) * (*v - *s.mean);
    s.sd = std::sqrt(ss / static_cast<double>(s.n - 1));
  }
  return s;
}

struct Paired {
  std::size_t n = 0;                  ///< seeds where both ran
  std::optional<double> mean_a;       ///< TILAM's mean over those seeds
  std::optional<double> mean_b;       ///< the baseline's
  std::optional<double> ratio;        ///< mean_a / mean_b (nullopt when mean_b is 0)
  std::optional<double> mean_diff;    ///< mean of a - b
  std::optional<double> spread;       ///< sample sd of a - b
  bool worse_beyond_spread = false;   ///< mean_diff > spread
  bool better_beyond_spread = false;  ///< mean_diff < -spread
};

/// a and b indexed by seed alike.
inline Paired pairedComparison(const std::vector<std::optional<double>>& a,
                               const std::vector<std::optional<double>>& b) {
  Paired p;
  std::vector<std::optional<double>> pa, pb, diff;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    if (!a[i] || !b[i]) continue;
    pa.push_back(a[i]);
    pb.push_back(b[i]);
    diff.push_back(*a[i] - *b[i]);
  }
  p.n = diff.size();
  if (p.n == 0) return p;
  p.mean_a = summarize(pa).mean;
  p.mean_b = summarize(pb).mean;
  if (*p.mean_b > 0.0) p.ratio = *p.mean_a / *p.mean_b;
  const Summary d = summarize(diff);
  p.mean_diff = d.mean;
  p.spread = d.sd;
  if (p.spread) {
    p.worse_beyond_spread = *p.mean_diff > *p.spread;
    p.better_beyond_spread = *p.mean_diff < -*p.spread;
  }
  return p;
}

}  // namespace tilam::cli::study
