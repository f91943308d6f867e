// Ground separation of maps: progressive morphological openings of a grid of lowest points (map_ground.h).
#include "tilam/core/ground/map_ground.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>

#include "../settings_check.h"

namespace tilam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The running minimum (or maximum, Less = std::greater) of half-width w along one row of a grid: out[i] =
/// extreme of in[i - w .. i + w] (clipped to the row), by van Herk / Gil-Werman in three comparisons per
/// element whatever w. `stride` steps between the elements of `in` (out is contiguous), so that the same code
/// filters rows and columns.
/// `neutral` is the value that loses every comparison (+inf for a minimum); scratch holds 2 (n + 2w + 2w+1).
template <typename Less>
void runningExtreme(const double* in, double* out, std::size_t n, std::size_t stride, std::size_t w, double neutral,
                    std::vector<double>& scratch, Less less) {
  const std::size_t k = 2 * w + 1;
  const std::size_t padded = ((n + 2 * w + k - 1) / k) * k;  // a whole number of blocks of k
  scratch.resize(2 * padded);
  double* forward = scratch.data();
  double* backward = scratch.data() + padded;
  const auto at = [&](std::size_t j) { return j >= w && j - w < n ? in[(j - w) * stride] : neutral; };
  for (std::size_t block = 0; block < padded; block += k) {
    forward[block] = at(block);
    for (std::size_t j = block + 1; j < block + k; ++j) {
      const double v = at(j);
      forward[j] = less(v, forward[j - 1]) ? v : forward[j - 1];
    }
    backward[block + k - 1] = at(block + k - 1);
    for (std::size_t j = block + k - 1; j-- > block;) {
      const double v = at(j);
      backward[j] = less(v, backward[j + 1]) ? v : backward[j + 1];
    }
  }
  // The window of out[i] is padded [i, i + 2w]: the tail of i's block and the head of the next one.
  for (std::size_t i = 0; i < n; ++i) {
    const double a = backward[i], b = forward[i + 2 * w];
    out[i] = less(a, b) ? a : b;
  }
}

/// A square grey-level filter of half-width w cells (separable: rows, then columns), in place.
template <typename Less>
void squareFilter(std::vector<double>& grid, std::size_t nx, std::size_t ny, std::size_t w, double neutral,
                  std::vector<double>& line, std::vector<double>& scratch, Less less) {
  line.resize(std::max(nx, ny));
  for (std::size_t y = 0; y < ny; ++y) {
    runningExtreme(grid.data() + y * nx, line.data(), nx, 1, w, neutral, scratch, less);
    std::copy(line.begin(), line.begin() + static_cast<std::ptrdiff_t>(nx),
              grid.begin() + static_cast<std::ptrdiff_t>(y * nx));
  }
  for (std::size_t x = 0; x < nx; ++x) {
    runningExtreme(grid.data() + x, line.data(), ny, nx, w, neutral, scratch, less);
    for (std::size_t y = 0; y < ny; ++y) grid[y * nx + x] = line[y];
  }
}

/// The grey opening of `lowest` (+inf: empty cell) with a square of half-width w: erosion, then dilation of
/// the cells that the erosion reached. Cells with data get a finite value, at most their own.
void opening(const std::vector<double>& lowest, std::size_t nx, std::size_t ny, std::size_t w, std::vector<double>& out,
             std::vector<double>& line, std::vector<double>& scratch) {
  out = lowest;
  squareFilter(out, nx, ny, w, kInf, line, scratch, std::less<double>());
  for (double& v : out)
    if (v == kInf) v = -kInf;  // no data within w: nothing to dilate
  squareFilter(out, nx, ny, w, -kInf, line, scratch, std::greater<double>());
}

/// Where a point falls in the grid: its cell and its position in cell units from the grid's corner.
struct GridFrame {
  double x0 = 0.0, y0 = 0.0, cell = 1.0;
  std::size_t nx = 0, ny = 0;
  double u(double x) const { return (x - x0) / cell; }
  double v(double y) const { return (y - y0) / cell; }
  /// u, v in [0, n * cell] by construction of the frame (the extent check): the casts are in range.
  std::size_t column(double u_cells) const { return std::min(nx - 1, static_cast<std::size_t>(u_cells)); }
  std::size_t row(double v_cells) const { return std::min(ny - 1, static_cast<std::size_t>(v_cells)); }
};

}  // namespace

Status MapGroundSettings::validate() const {
  using core_detail::fieldError;
  using core_detail::isPositive;
  constexpr const char* kName = "map ground settings";
  if (!(isPositive(cell_size_m) && cell_size_m >= 0.01))
    return Error(fieldError(kName, "cell_size_m", cell_size_m, ">= 0.01"));
  if (!(isPositive(max_object_size_m) && max_object_size_m >= cell_size_m && max_object_size_m <= 1000.0 * cell_size_m))
    return Error(fieldError(kName, "max_object_size_m", max_object_size_m, "in [cell_size_m, 1000 cell_size_m]"));
  if (!isPositive(limit_slope)) return Error(fieldError(kName, "limit_slope", limit_slope, "> 0"));
  if (!isPositive(limit_dz_m)) return Error(fieldError(kName, "limit_dz_m", limit_dz_m, "> 0"));
  if (!(std::isfinite(max_cells) && max_cells >= 1.0 && max_cells <= 1e9))
    return Error(fieldError(kName, "max_cells", max_cells, "in [1, 1e9]"));
  return Status::ok();
}

Result<std::vector<PointLabel>> classifyGroundInMap(const PointCloud& cloud, const MapGroundSettings& settings) {
  TILAM_RETURN_IF_ERROR(settings.validate());
  if (auto s = cloud.validate(); !s) return s.error().withContext("map ground filter");
  const std::size_t n = cloud.size();
  if (n == 0) return std::vector<PointLabel>{};

  // The grid over the x-y extent; its size is checked in doubles before anything becomes an index.
  double x_min = kInf, y_min = kInf, x_max = -kInf, y_max = -kInf;
  for (const Eigen::Vector3d& p : cloud.points) {
    x_min = std::min(x_min, p.x());
    x_max = std::max(x_max, p.x());
    y_min = std::min(y_min, p.y());
    y_max = std::max(y_max, p.y());
  }
  const double c = settings.cell_size_m;
  const double columns = std::floor((x_max - x_min) / c) + 1.0, rows = std::floor((y_max - y_min) / c) + 1.0;
  if (!(columns * rows <= settings.max_cells)) {
    std::ostringstream s;
    s << "map ground filter: the cloud spans " << x_max - x_min << " m x " << y_max - y_min << " m (x from " << x_min
      << " to " << x_max << ", y from " << y_min << " to " << y_max << "), " << columns * rows << " cells of " << c
      << " m, more than max_cells = " << settings.max_cells << "; crop the cloud or use larger cells";
    return Error(s.str());
  }
  GridFrame g{x_min, y_min, c, static_cast<std::size_t>(columns), static_cast<std::size_t>(rows)};
  const std::size_t cells = g.nx * g.ny;

  // 1. The two lowest z of every cell; a lone lowest point is skipped: more below the second than ground can be
  // within one cell (limit_dz_m + limit_slope * cell_size_m).
  const double lone_gap_m = settings.limit_dz_m + settings.limit_slope * c;
  std::vector<double> lowest(cells, kInf), second(cells, kInf);
  for (const Eigen::Vector3d& p : cloud.points) {
    const std::size_t k = g.row(g.v(p.y())) * g.nx + g.column(g.u(p.x()));
    if (p.z() < lowest[k]) {
      second[k] = lowest[k];
      lowest[k] = p.z();
    } else if (p.z() < second[k]) {
      second[k] = p.z();
    }
  }
  for (std::size_t k = 0; k < cells; ++k)
    if (second[k] != kInf && second[k] - lowest[k] > lone_gap_m) lowest[k] = second[k];
  second.clear();
  second.shrink_to_fit();

  // 2. Progressive openings: a cell that an opening of half-width w lowers by more than the threshold of w is
  // an object.
  const auto max_w = static_cast<std::size_t>(std::max(1.0, std::ceil(settings.max_object_size_m / (2.0 * c))));
  std::vector<char> object(cells, 0);
  std::vector<double> opened, line, scratch;
  for (std::size_t w = 1; w <= max_w; ++w) {
    opening(lowest, g.nx, g.ny, w, opened, line, scratch);
    const double threshold = settings.limit_dz_m + settings.limit_slope * static_cast<double>(w) * c;
    for (std::size_t k = 0; k < cells; ++k)
      if (lowest[k] != kInf && lowest[k] - opened[k] > threshold) object[k] = 1;
  }

  // 3. The surface: lowest points of ground cells, the widest opening under objects; +inf where empty.
  std::vector<double>& surface = lowest;
  for (std::size_t k = 0; k < cells; ++k)
    if (object[k]) surface[k] = opened[k];
  opened.clear();
  opened.shrink_to_fit();

  // 4. Each point against the bilinear surface between cell centres. A missing neighbour (an empty cell)
  // takes the point's own cell's value; the gradient, by central differences where both neighbours are ground
  // cells (one-sided otherwise), is clamped to limit_slope per axis.
  const auto value = [&](std::size_t col, std::size_t row, double own) {
    const double v = surface[row * g.nx + col];
    return v == kInf ? own : v;
  };
  std::vector<double> rise(cells, 0.0);
  for (std::size_t row = 0; row < g.ny; ++row) {
    for (std::size_t col = 0; col < g.nx; ++col) {
      const double own = surface[row * g.nx + col];
      if (own == kInf) continue;
      const auto gradient = [&](std::size_t lo_col, std::size_t lo_row, std::size_t hi_col, std::size_t hi_row,
                                bool has_lo, bool has_hi) {
        // Only ground cells: an object's cell holds the opening, a guess of the ground under it.
        const auto ground = [&](std::size_t k) { return object[k] ? kInf : surface[k]; };
        const double lo = has_lo ? ground(lo_row * g.nx + lo_col) : kInf;
        const double hi = has_hi ? ground(hi_row * g.nx + hi_col) : kInf;
        double d = 0.0;
        if (lo != kInf && hi != kInf)
          d = (hi - lo) / (2.0 * c);
        else if (hi != kInf)
          d = (hi - own) / c;
        else if (lo != kInf)
          d = (own - lo) / c;
        return std::min(std::abs(d), settings.limit_slope);
      };
      const double gx = gradient(col - 1, row, col + 1, row, col > 0, col + 1 < g.nx);
      const double gy = gradient(col, row - 1, col, row + 1, row > 0, row + 1 < g.ny);
      rise[row * g.nx + col] = 0.5 * c * (gx + gy);
    }
  }

  std::vector<PointLabel> labels(n, PointLabel::NonGround);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    const double u = g.u(p.x()), v = g.v(p.y());
    const std::size_t col = g.column(u), row = g.row(v);
    const double own = surface[row * g.nx + col];
    // The four cell centres around the point: (col0, row0) .. (col0 + 1, row0 + 1), clipped to the grid.
    const double fu = u - 0.5, fv = v - 0.5;
    const std::size_t col0 = fu <= 0.0 ? 0 : std::min(g.nx - 1, static_cast<std::size_t>(fu));
    const std::size_t row0 = fv <= 0.0 ? 0 : std::min(g.ny - 1, static_cast<std::size_t>(fv));
    const std::size_t col1 = std::min(g.nx - 1, col0 + 1), row1 = std::min(g.ny - 1, row0 + 1);
    const double tu = std::clamp(fu - static_cast<double>(col0), 0.0, 1.0);
    const double tv = std::clamp(fv - static_cast<double>(row0), 0.0, 1.0);
    const double z00 = value(col0, row0, own), z10 = value(col1, row0, own);
    const double z01 = value(col0, row1, own), z11 = value(col1, row1, own);
    const double s = (1.0 - tv) * ((1.0 - tu) * z00 + tu * z10) + tv * ((1.0 - tu) * z01 + tu * z11);
    const double above = p.z() - s;
    if (above >= -settings.limit_dz_m && above <= settings.limit_dz_m + rise[row * g.nx + col])
      labels[i] = PointLabel::Ground;
  }
  return labels;
}

}  // namespace tilam
