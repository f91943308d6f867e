#pragma once
// The VTK 3D view inside a Qt widget: draws a Scene (scene.h), one viewport or two side by side.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <QWidget>

#include "tilam/core/result.h"
#include "tilam/inspector/scene.h"

namespace tilam::widgets {

/// A 3D view of one scene, or of two scenes side by side with one camera (a merge before and after).
/// GUI thread only (its scene data is built on its own worker threads). Coordinates are shifted by one vector per scene
/// set (shift()) before they become VTK's floats; picked points are returned in the world frame again, in double
/// precision.
class SceneView : public QWidget {
  Q_OBJECT

 public:
  explicit SceneView(QWidget* parent = nullptr);
  ~SceneView() override;

  /// Shows `scene` alone, in place of what was shown, with the scene's camera preset.
  void setScene(inspector::Scene scene);
  /// Shows `scene` in place of what was shown, the camera staying where it is (a live view's next state): as
  /// setScene when nothing is shown yet.
  void updateScene(inspector::Scene scene);
  /// Shows `left` and `right` side by side with a shared camera (the preset of `left`).
  void setSplitScenes(inspector::Scene left, inspector::Scene right);
  /// Shows one cloud in world coordinates (convenience for a single cloud file).
  void setCloud(PointCloud cloud, inspector::ColorMode mode);
  /// The scenes shown (one, or two when split).
  const std::vector<inspector::Scene>& scenes() const;

  /// Recolours every cloud layer that is not ColorMode::Fixed.
  void setCloudColorMode(inspector::ColorMode mode);
  /// Point size of every cloud layer, pixels.
  void setPointSize(float size_px);
  /// Shows or hides the layer `name` (in both viewports); unknown names are ignored.
  void setLayerVisible(const std::string& name, bool visible);
  bool isLayerVisible(const std::string& name) const;
  void setCameraPreset(inspector::CameraPreset preset);

  /// The level of detail: a cloud layer above `octree_threshold_points` is drawn from an octree
  /// (point_octree.h), its nodes chosen per camera under a point budget and drawn progressively; smaller
  /// layers are drawn whole, in one frame (a first frame of 200 k points drawn whole took 0.27 s under Mesa's
  /// software renderer; a live scan of 45 k points 30-70 ms the first time, and with the threshold at the first
  /// frame's points it is drawn in frames of at most ~25 k).
  struct LodSettings {
    std::size_t octree_threshold_points = 25'000;
    /// Points drawn at rest: 10 M-point maps draw in about 0.8 s under Mesa's software renderer and look as
    /// the full cloud at 1280x800 (README, `--bench render`).
    std::size_t rest_budget_points = 2'500'000;
    /// Points drawn while the camera moves (about 0.1 s a frame under Mesa's software renderer).
    std::size_t moving_budget_points = 400'000;
    /// Nodes are refined while their point spacing projects to at least this many pixels; 0 with an
    /// unlimited rest budget draws every point.
    double min_spacing_px = 0.7;
    /// When not 0: when the camera stops (and after a new scene's first frame, which draws this many points)
    /// the rest budget is drawn progressively, coarse nodes first: a first frame of this many points, then
    /// frames of as many points as the measured drawing rate allows in about 12 ms, one per event-loop turn,
    /// each over the last one's colour and depth. The GUI thread is never held for a whole rest frame (0.4 s for
    /// 2.5 M points under Mesa's software renderer), and the picture is the same as a one-shot frame's (README,
    /// `--bench render`). 0: one frame.
    std::size_t refine_points_per_frame = 25'000;
    [[nodiscard]] Status validate() const;  ///< names the bad field
  };
  /// Takes effect with the next scene (the threshold) and the next frame (budgets). Throws
  /// std::invalid_argument when `settings` do not validate.
  void setLodSettings(const LodSettings& settings);
  LodSettings lodSettings() const;
  /// Shorthand for the octree threshold of setLodSettings.
  void setLodThreshold(std::size_t points);
  /// Draws the moving budget (set while the camera moves; settable for measurements) or the rest budget.
  void setInteractiveLod(bool on);
  /// Points the current node choice draws (every viewport; layers drawn whole count whole).
  std::size_t drawnPoints() const;

  /// Scenes are built (colours, octrees, VTK arrays) on a worker thread and shown when done; a newer scene
  /// supersedes one still building. Whether a scene set is still building.
  bool building() const;
  /// Blocks until the last scene set is built and shown (without processing events); false on timeout.
  /// pickPoint, renderNow and saveScreenshot wait by themselves.
  bool waitUntilBuilt(double timeout_s);
  /// Whether the rest budget is being drawn progressively (over the next event-loop turns).
  bool refining() const;
  /// Processes events until the last scene set is built and its rest frame drawn (refinement included), so
  /// that a grab of the window shows it whole; false on timeout.
  bool waitUntilDrawn(double timeout_s);
  /// Whether the GL shaders of the scenes' props are compiled: when first shown, the view draws one prop of
  /// each kind in a frame it does not show (Mesa's software renderer takes 0.15-0.25 s to compile them, which
  /// would otherwise stall the first scene's first frame).
  bool warmedUp() const;

  /// The world point (double precision) of the cloud point nearest to widget pixel (x, y), top-left origin;
  /// empty when no point is within a few pixels.
  std::optional<Eigen::Vector3d> pickPoint(int x, int y);
  /// In measure mode a click picks a point; every second pick draws the segment and emits distanceMeasured.
  void setMeasureMode(bool on);
  bool measureMode() const;

  /// Whether the moving budget is drawn now (while the camera moves, and for the first frame of a large
  /// cloud until the event loop draws the rest budget).
  bool showsDecimatedCopy() const;

  /// Wall-clock seconds of the last scene shown: building its data (worker thread), and rendering its first
  /// frame (GUI thread).
  struct Timings {
    double build_s = 0.0;
    double first_frame_s = 0.0;
  };
  Timings lastTimings() const;

  /// The world-to-view shift (subtracted before coordinates become floats).
  Eigen::Vector3d shift() const;
  /// Renders now; returns the wall-clock seconds the render took.
  double renderNow();
  /// Renders and writes the view as PNG (atomically: temp file, then rename). The error names the path.
  /// `render` false: writes the frame drawn last as it is (e.g. the result of a progressive refinement).
  [[nodiscard]] Status saveScreenshot(const std::filesystem::path& png, bool render = true);

 signals:
  /// A click picked this world point.
  void pointPicked(double x_m, double y_m, double z_m);
  /// Measure mode: the distance between the last two picked points.
  void distanceMeasured(double distance_m);

 private:
  void showEvent(QShowEvent* event) override;
  void warmUp();
  void startBuild(bool keep_camera);
  void install(std::uint64_t generation);
  /// Shows built scenes (of `scenes()`) in place of the shown ones; `generation` 0: not a scene set (no
  /// refinement follows).
  void showBuilt(struct BuiltScenes built, bool keep_camera, std::uint64_t generation);
  /// Takes the shown scene down (its renderers stop drawing; releaseRetired frees them).
  void retireShown();
  /// Releases the replaced scenes' actors a batch per event-loop turn.
  void releaseRetired();
  void selectNodes();
  void refine();
  void redraw();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Renders `scenes` (one, or two side by side) in a fresh top-level view of width x height pixels and writes
/// the PNG. Needs a QApplication and a display (Xvfb will do).
[[nodiscard]] Status renderScenesToPng(std::vector<inspector::Scene> scenes, int width, int height,
                                       const std::filesystem::path& png);

}  // namespace tilam::widgets
