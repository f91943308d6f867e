#pragma once
// What a 3D view shows, as plain data: point layers, polylines, markers, surfaces, a legend and a camera.
// Built by scenes.h from a document, drawn by SceneView. No Qt, no VTK: scenes are built and tested
// without a display, and handed between threads as values.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/point_cloud.h"

namespace tilam::inspector {

/// An 8-bit sRGB colour.
struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb& a, const Rgb& b) { return a.r == b.r && a.g == b.g && a.b == b.b; }
};

/// How the points of a cloud layer are coloured.
enum class ColorMode {
  Class,      ///< ground green, non-ground red, unknown grey (paper Fig. 3)
  Height,     ///< by z over the layer's range (viridis)
  Intensity,  ///< by intensity over its 1st..99th percentile (grey ramp); Height when the cloud has none
  ScanIndex,  ///< a categorical colour per value of `line` (maps: the scan index); Height when absent
  Fixed,      ///< CloudLayer::color for every point
};

const char* toString(ColorMode mode);  ///< "class", "height", "intensity", "scan", "fixed"
/// Parses the names above; empty when unknown.
std::optional<ColorMode> colorModeFromString(const std::string& name);

/// Where the camera looks from when a scene is shown.
enum class CameraPreset {
  ThreeQuarter,  ///< from behind and above the start of the path (or the cloud's -x -y corner)
  Top,           ///< straight down, x to the right, y up
  Side,          ///< from -y, horizontally
  FollowPath,    ///< behind the end of the scene's path, looking along it
};

const char* toString(CameraPreset preset);  ///< "3/4", "top", "side", "follow"
/// Parses the names above; empty when unknown.
std::optional<CameraPreset> cameraPresetFromString(const std::string& name);

/// Points in the world frame (metres, double precision). The view subtracts one shift for the whole scene
/// before handing coordinates to VTK's floats, so UTM-sized coordinates keep millimetres.
struct CloudLayer {
  std::string name;    ///< unique in the scene: the layer toggles refer to it
  std::string legend;  ///< legend text; empty: the layer is not in the legend
  PointCloud cloud;
  ColorMode color_mode = ColorMode::Class;
  Rgb color{200, 200, 200};  ///< for ColorMode::Fixed, and the legend swatch
  float point_size_px = 2.0f;
  double opacity = 1.0;
};

/// A polyline (trajectory), drawn as a tube; dashed lines are tube segments.
struct PolylineLayer {
  std::string name;
  std::string legend;
  std::vector<Eigen::Vector3d> points;
  Rgb color{255, 255, 255};
  bool dashed = false;
  double radius_m = 0.04;
};

/// Crosses (ground-truth markers) on a set of points.
struct MarkerLayer {
  std::string name;
  std::string legend;
  std::vector<Eigen::Vector3d> points;
  Rgb color{255, 220, 0};
  double size_m = 0.35;  ///< arm length of each cross
};

/// A triangulated surface coloured by one value per vertex (the terrain model's slope, or the predicted sigma
/// of its constraint).
struct SurfaceLayer {
  std::string name;
  std::string legend;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;  ///< vertex indices
  std::vector<double> values;                 ///< one per vertex; NaN: no value there (drawn in nan_color)
  std::string value_title;                    ///< the colour bar's title, with unit: "slope (deg)"
  double value_min = 0.0, value_max = 1.0;    ///< colour range; values outside take its end colours
  /// The ramp is spaced by log10 of the value (value_min > 0), the colour bar still labelled in the value's unit.
  bool log_scale = false;
  Rgb nan_color{110, 110, 110};  ///< for NaN values
  std::string nan_legend;        ///< legend entry for NaN values when some vertex has one; empty: none
  double opacity = 1.0;
};

/// A flat ribbon around a path: a trajectory's uncertainty corridor. At each centre point the ribbon reaches
/// half_width_m to either side along the horizontal normal of the path, to left and right.
struct BandLayer {
  std::string name;
  std::string legend;
  std::vector<Eigen::Vector3d> centre;  ///< the path's points the band is built on
  std::vector<double> half_width_m;     ///< one per centre point
  std::vector<Eigen::Vector3d> left;    ///< centre + half_width * n, n the path's unit normal to the left
  std::vector<Eigen::Vector3d> right;   ///< centre - half_width * n
  Rgb color{40, 140, 255};
  double opacity = 0.45;
};

/// One viewport's content.
struct Scene {
  std::string title;               ///< top-left caption
  std::vector<std::string> notes;  ///< more caption lines (numbers: counts, ICP quality)
  std::vector<CloudLayer> clouds;
  std::vector<PolylineLayer> polylines;
  std::vector<MarkerLayer> markers;
  std::vector<SurfaceLayer> surfaces;
  std::vector<BandLayer> bands;  ///< drawn under the polylines
  CameraPreset camera = CameraPreset::ThreeQuarter;
  /// The path the FollowPath and ThreeQuarter presets use (world frame); may be empty.
  std::vector<Eigen::Vector3d> path;
  /// The camera frames the polylines, markers, surfaces and bands only (a trajectory view), not the points.
  bool frame_path_only = false;
  bool show_legend = true;
  /// Show a colour bar for the first cloud layer's Height/Intensity ramp or the first surface's values.
  bool show_color_bar = true;

  bool empty() const {
    return clouds.empty() && polylines.empty() && markers.empty() && surfaces.empty() && bands.empty();
  }
  std::size_t numPoints() const;
};

/// The palette (shared by the view, the legend and the tests).
namespace palette {
inline constexpr Rgb kGround{60, 200, 75};
inline constexpr Rgb kNonGround{225, 50, 45};
inline constexpr Rgb kUnknown{170, 170, 170};
inline constexpr Rgb kTilam{40, 140, 255};
inline constexpr Rgb kIcpSlam{255, 150, 30};
inline constexpr Rgb kOdometry{200, 90, 230};
inline constexpr Rgb kGroundTruth{240, 240, 240};
inline constexpr Rgb kMarker{255, 220, 0};
inline constexpr Rgb kMergeTarget{70, 160, 255};
inline constexpr Rgb kMergeSource{255, 140, 0};
/// Viridis end points and middle, linear in between, t in [0, 1].
Rgb ramp(double t);
/// Grey ramp for intensities, t in [0, 1].
Rgb grey(double t);
/// Categorical colours (Tableau 10), cycling.
Rgb category(int index);
Rgb forLabel(PointLabel label);
}  // namespace palette

}  // namespace tilam::inspector
