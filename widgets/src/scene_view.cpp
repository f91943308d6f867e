#include "tilam/widgets/scene_view.h"

#include <QVTKOpenGLNativeWidget.h>
#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkDataSet.h>
#include <vtkFloatArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkIdTypeArray.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkLegendBoxActor.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkOpenGLState.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPointPicker.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPropCollection.h>
#include <vtkProperty.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkTubeFilter.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>
#include <QApplication>
#include <QEventLoop>
#include <QPointer>
#include <QTimer>
#include <QVBoxLayout>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <utility>

#include "tilam/inspector/cloud_colors.h"
#include "tilam/inspector/point_octree.h"
#include "tilam/io/atomic_file.h"

namespace tilam::widgets {

using inspector::BandLayer;
using inspector::CameraPreset;
using inspector::CloudColors;
using inspector::CloudLayer;
using inspector::ColorMode;
using inspector::MarkerLayer;
using inspector::PolylineLayer;
using inspector::Rgb;
using inspector::Scene;
using inspector::SurfaceLayer;
namespace palette = inspector::palette;

namespace {

template <class T>
using Ptr = vtkSmartPointer<T>;

// How long the entry points that need the built scene (pick, render, screenshot) wait for it.
constexpr double kWaitForBuild_s = 600.0;

// Axis-aligned bounds of everything in the scenes, world frame.
struct Bounds {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  void add(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool valid() const { return (hi.array() >= lo.array()).all(); }
  Eigen::Vector3d center() const { return valid() ? Eigen::Vector3d(0.5 * (lo + hi)) : Eigen::Vector3d::Zero(); }
};

// The bounds the camera frames: every polyline, marker, surface and band vertex, and the 0.5 % .. 99.5 % range of the
// cloud points per axis (a few far, stray returns would otherwise shrink the scene to a dot).
Bounds sceneBounds(const std::vector<Scene>& scenes, bool for_camera = false) {
  Bounds b;
  std::array<std::vector<double>, 3> coords;
  for (const Scene& s : scenes) {
    const bool path_only = for_camera && s.frame_path_only &&
                           !(s.polylines.empty() && s.markers.empty() && s.surfaces.empty() && s.bands.empty());
    for (const CloudLayer& l : s.clouds) {
      if (path_only) break;
      const std::size_t stride = std::max<std::size_t>(1, l.cloud.size() / 200'000);
      for (std::size_t i = 0; i < l.cloud.size(); i += stride)
        for (int k = 0; k < 3; ++k) coords[k].push_back(l.cloud.points[i][k]);
    }
    for (const PolylineLayer& l : s.polylines)
      for (const auto& p : l.points) b.add(p);
    for (const MarkerLayer& l : s.markers)
      for (const auto& p : l.points) b.add(p);
    for (const SurfaceLayer& l : s.surfaces)
      for (const auto& p : l.vertices) b.add(p);
    for (const BandLayer& l : s.bands)
      for (const auto* side : {&l.left, &l.right})
        for (const auto& p : *side) b.add(p);
  }
  if (!coords[0].empty()) {
    Eigen::Vector3d lo, hi;
    for (int k = 0; k < 3; ++k) {
      std::vector<double>& v = coords[k];
      const auto at = [&v](double q) {
        const auto n = static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1));
        std::nth_element(v.begin(), v.begin() + n, v.end());
        return v[static_cast<std::size_t>(n)];
      };
      lo[k] = at(0.005);
      hi[k] = at(0.995);
    }
    b.add(lo);
    b.add(hi);
  }
  return b;
}

void setColor(vtkProperty* property, const Rgb& c) { property->SetColor(c.r / 255.0, c.g / 255.0, c.b / 255.0); }

// The points `indices` of `cloud` (every point when null), shifted, as one poly-vertex cell, coloured by
// `colors`.
Ptr<vtkPolyData> cloudPolyData(const PointCloud& cloud, const std::vector<Rgb>& colors, const Eigen::Vector3d& shift,
                               const std::vector<std::uint32_t>* indices) {
  const std::size_t n = indices ? indices->size() : cloud.size();
  auto coords = Ptr<vtkFloatArray>::New();
  coords->SetNumberOfComponents(3);
  coords->SetNumberOfTuples(static_cast<vtkIdType>(n));
  float* xyz = coords->WritePointer(0, static_cast<vtkIdType>(3 * n));
  auto rgb = Ptr<vtkUnsignedCharArray>::New();
  rgb->SetName("colors");
  rgb->SetNumberOfComponents(3);
  rgb->SetNumberOfTuples(static_cast<vtkIdType>(n));
  unsigned char* c = rgb->WritePointer(0, static_cast<vtkIdType>(3 * n));
  auto connectivity = Ptr<vtkIdTypeArray>::New();
  connectivity->SetNumberOfTuples(static_cast<vtkIdType>(n));
  vtkIdType* ids = connectivity->WritePointer(0, static_cast<vtkIdType>(n));
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = indices ? (*indices)[k] : k;
    const Eigen::Vector3d p = cloud.points[i] - shift;
    xyz[3 * k] = static_cast<float>(p.x());
    xyz[3 * k + 1] = static_cast<float>(p.y());
    xyz[3 * k + 2] = static_cast<float>(p.z());
    c[3 * k] = colors[i].r;
    c[3 * k + 1] = colors[i].g;
    c[3 * k + 2] = colors[i].b;
    ids[k] = static_cast<vtkIdType>(k);
  }
  auto offsets = Ptr<vtkIdTypeArray>::New();
  offsets->SetNumberOfTuples(2);
  offsets->SetValue(0, 0);
  offsets->SetValue(1, static_cast<vtkIdType>(n));
  auto verts = Ptr<vtkCellArray>::New();
  verts->SetData(offsets, connectivity);
  auto points = Ptr<vtkPoints>::New();
  points->SetData(coords);
  auto poly = Ptr<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetVerts(verts);
  poly->GetPointData()->SetScalars(rgb);
  return poly;
}

// Line cells for `points`; dashed lines keep 0.25 m of every 0.4 m of arc length.
Ptr<vtkPolyData> polylinePolyData(const std::vector<Eigen::Vector3d>& pts, bool dashed, const Eigen::Vector3d& shift) {
  auto points = Ptr<vtkPoints>::New();
  auto lines = Ptr<vtkCellArray>::New();
  const auto add = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = p - shift;
    return points->InsertNextPoint(q.x(), q.y(), q.z());
  };
  if (!dashed) {
    std::vector<vtkIdType> ids;
    for (const auto& p : pts) ids.push_back(add(p));
    if (ids.size() >= 2) lines->InsertNextCell(static_cast<vtkIdType>(ids.size()), ids.data());
  } else {
    constexpr double kPeriod = 0.4, kOn = 0.25;
    double s = 0.0;
    std::vector<vtkIdType> dash;
    const auto flush = [&] {
      if (dash.size() >= 2) lines->InsertNextCell(static_cast<vtkIdType>(dash.size()), dash.data());
      dash.clear();
    };
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      const Eigen::Vector3d a = pts[i], b = pts[i + 1];
      const double len = (b - a).norm();
      double u = 0.0;
      while (u < len) {
        const double phase = std::fmod(s + u, kPeriod);
        const bool on = phase < kOn;
        const double to_switch = on ? kOn - phase : kPeriod - phase;
        const double step = std::min(to_switch, len - u);
        if (on) {
          if (dash.empty()) dash.push_back(add(a + (b - a) * (u / len)));
          dash.push_back(add(a + (b - a) * ((u + step) / len)));
        }
        u += step;
        if (on && step == to_switch) flush();
      }
      s += len;
    }
    flush();
  }
  auto poly = Ptr<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetLines(lines);
  return poly;
}

Ptr<vtkPolyData> markerPolyData(const MarkerLayer& layer, const Eigen::Vector3d& shift) {
  auto points = Ptr<vtkPoints>::New();
  auto lines = Ptr<vtkCellArray>::New();
  const double h = 0.5 * layer.size_m;
  for (const auto& p : layer.points) {
    const Eigen::Vector3d q = p - shift + Eigen::Vector3d(0, 0, 0.05);
    const Eigen::Vector3d arms[2][2] = {{{-h, -h, 0}, {h, h, 0}}, {{-h, h, 0}, {h, -h, 0}}};
    for (const auto& arm : arms) {
      const Eigen::Vector3d a = q + arm[0], b = q + arm[1];
      vtkIdType ids[2] = {points->InsertNextPoint(a.data()), points->InsertNextPoint(b.data())};
      lines->InsertNextCell(2, ids);
    }
  }
  auto poly = Ptr<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetLines(lines);
  return poly;
}

Ptr<vtkLookupTable> rampTable(double lo, double hi, bool grey_ramp) {
  auto table = Ptr<vtkLookupTable>::New();
  table->SetNumberOfTableValues(256);
  table->SetRange(lo, std::max(hi, lo + 1e-9));
  for (int i = 0; i < 256; ++i) {
    const Rgb c = grey_ramp ? palette::grey(i / 255.0) : palette::ramp(i / 255.0);
    table->SetTableValue(i, c.r / 255.0, c.g / 255.0, c.b / 255.0, 1.0);
  }
  table->Build();
  return table;
}

// A surface's colours: the ramp over its range (spaced by log10 of the value for a log layer), NaN in its
// nan_color.
Ptr<vtkLookupTable> surfaceTable(const SurfaceLayer& layer) {
  auto table = rampTable(layer.value_min, layer.value_max, false);
  if (layer.log_scale && layer.value_min > 0.0) table->SetScaleToLog10();
  table->SetNanColor(layer.nan_color.r / 255.0, layer.nan_color.g / 255.0, layer.nan_color.b / 255.0, 1.0);
  return table;
}

// A band as a strip of triangles between its left and right edges, shifted.
Ptr<vtkPolyData> bandPolyData(const BandLayer& layer, const Eigen::Vector3d& shift) {
  auto points = Ptr<vtkPoints>::New();
  auto polys = Ptr<vtkCellArray>::New();
  const std::size_t n = std::min(layer.left.size(), layer.right.size());
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d l = layer.left[i] - shift, r = layer.right[i] - shift;
    points->InsertNextPoint(l.data());
    points->InsertNextPoint(r.data());
    if (i == 0) continue;
    const auto a = static_cast<vtkIdType>(2 * i - 2);  // the previous left, right; then this left, right
    const vtkIdType first[3] = {a, a + 1, a + 3}, second[3] = {a, a + 3, a + 2};
    polys->InsertNextCell(3, first);
    polys->InsertNextCell(3, second);
  }
  auto poly = Ptr<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  return poly;
}

Ptr<vtkPolyData> surfacePolyData(const SurfaceLayer& layer, const Eigen::Vector3d& shift) {
  auto points = Ptr<vtkPoints>::New();
  points->SetNumberOfPoints(static_cast<vtkIdType>(layer.vertices.size()));
  for (std::size_t i = 0; i < layer.vertices.size(); ++i) {
    const Eigen::Vector3d q = layer.vertices[i] - shift;
    points->SetPoint(static_cast<vtkIdType>(i), q.data());
  }
  auto polys = Ptr<vtkCellArray>::New();
  for (const auto& t : layer.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  auto values = Ptr<vtkFloatArray>::New();
  values->SetName("values");
  values->SetNumberOfTuples(static_cast<vtkIdType>(layer.values.size()));
  for (std::size_t i = 0; i < layer.values.size(); ++i)
    values->SetValue(static_cast<vtkIdType>(i), static_cast<float>(layer.values[i]));
  auto poly = Ptr<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  poly->GetPointData()->SetScalars(values);
  return poly;
}

// A filled square, the legend's swatch.
Ptr<vtkPolyData> swatch() {
  auto points = Ptr<vtkPoints>::New();
  points->InsertNextPoint(0, 0, 0);
  points->InsertNextPoint(1, 0, 0);
  points->InsertNextPoint(1, 1, 0);
  points->InsertNextPoint(0, 1, 0);
  auto polys = Ptr<vtkCellArray>::New();
  const vtkIdType ids[4] = {0, 1, 2, 3};
  polys->InsertNextCell(4, ids);
  auto poly = Ptr<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  return poly;
}

Ptr<vtkRenderer> sceneRenderer() {
  auto renderer = Ptr<vtkRenderer>::New();
  renderer->GradientBackgroundOn();
  renderer->SetBackground(0.09, 0.10, 0.13);
  renderer->SetBackground2(0.22, 0.25, 0.31);
  return renderer;
}

// The actors of the scene's kinds of props (install and the shader warm-up make theirs here).
Ptr<vtkActor> cloudActor(Ptr<vtkPolyData> poly, float point_size_px, double opacity) {
  auto mapper = Ptr<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  auto actor = Ptr<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetPointSize(point_size_px);
  actor->GetProperty()->SetOpacity(opacity);
  actor->GetProperty()->LightingOff();
  return actor;
}

Ptr<vtkActor> surfaceActor(Ptr<vtkPolyData> poly, Ptr<vtkLookupTable> table, double lo, double hi, double opacity) {
  auto mapper = Ptr<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  mapper->SetLookupTable(table);
  mapper->SetScalarRange(lo, hi);
  mapper->SetScalarModeToUsePointData();
  mapper->ScalarVisibilityOn();
  auto actor = Ptr<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetOpacity(opacity);
  actor->GetProperty()->SetAmbient(0.35);
  actor->GetProperty()->SetDiffuse(0.75);
  return actor;
}

// A band's actor: flat (unlit), in one colour, translucent.
Ptr<vtkActor> bandActor(Ptr<vtkPolyData> poly, const Rgb& color, double opacity) {
  auto mapper = Ptr<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  mapper->ScalarVisibilityOff();
  auto actor = Ptr<vtkActor>::New();
  actor->SetMapper(mapper);
  setColor(actor->GetProperty(), color);
  actor->GetProperty()->SetOpacity(opacity);
  actor->GetProperty()->LightingOff();
  return actor;
}

Ptr<vtkActor> tubeActor(Ptr<vtkPolyData> lines, const Rgb& color, double radius_m) {
  auto tubes = Ptr<vtkTubeFilter>::New();
  tubes->SetInputData(lines);
  tubes->SetRadius(radius_m);
  tubes->SetNumberOfSides(8);
  tubes->CappingOn();
  auto mapper = Ptr<vtkPolyDataMapper>::New();
  mapper->SetInputConnection(tubes->GetOutputPort());
  mapper->ScalarVisibilityOff();
  auto actor = Ptr<vtkActor>::New();
  actor->SetMapper(mapper);
  setColor(actor->GetProperty(), color);
  actor->GetProperty()->SetAmbient(0.5);
  return actor;
}

// Caption and colour-bar text in proportion to the view: 16 px at 800 px height, 10 px at least.
int fontSize(int view_height_px, int size_at_800) {
  return std::max(10, static_cast<int>(std::lround(size_at_800 * view_height_px / 800.0)));
}

void styleText(vtkTextProperty* text, int size) {
  text->SetFontFamilyToArial();
  text->SetFontSize(size);
  text->SetColor(0.93, 0.94, 0.96);
  text->ShadowOff();
}

}  // namespace

// A cloud layer's data, built on a worker thread: its colours' legend facts, and the VTK arrays of each octree
// node (or of the whole layer when it has no octree).
struct BuiltLayer {
  std::optional<inspector::ColorRamp> ramp;
  ColorMode mode_used = ColorMode::Class;
  std::vector<std::int32_t> scan_values;  // the first ten distinct scan indices (ScanIndex legend)
  std::shared_ptr<const inspector::PointOctree> octree;
  std::vector<Ptr<vtkPolyData>> polys;  // one per octree node, or one
};

// Everything a scene set needs that is worth a thread: built from the scenes alone, shown by install().
struct BuiltScenes {
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  Bounds camera_bounds;  // what the camera presets frame (sceneBounds for the camera: quantiles of the points)
  std::vector<std::vector<BuiltLayer>> layers;  // [scene][cloud layer]
  double build_s = 0.0;
};

// One build on its worker thread. The GUI thread waits on `done` (waitUntilBuilt) or is called back.
struct BuildJob {
  std::uint64_t generation = 0;
  std::atomic<bool> cancel{false};
  std::mutex mutex;
  std::condition_variable cv;
  bool done = false;
  std::optional<BuiltScenes> result;  // empty when cancelled
};

namespace {

BuiltScenes buildScenes(const std::vector<Scene>& scenes, std::optional<ColorMode> override_mode,
                        std::size_t octree_threshold, const std::atomic<bool>& cancel) {
  const auto start = std::chrono::steady_clock::now();
  BuiltScenes out;
  // Whole metres: the shift is then exact in every format and readable in a debugger.
  out.shift = sceneBounds(scenes).center().array().round().matrix();
  out.camera_bounds = sceneBounds(scenes, true);
  for (const Scene& scene : scenes) {
    std::vector<BuiltLayer>& layers = out.layers.emplace_back();
    for (const CloudLayer& layer : scene.clouds) {
      if (cancel) return out;
      const ColorMode mode = override_mode && layer.color_mode != ColorMode::Fixed ? *override_mode : layer.color_mode;
      // The colours alongside the octree (independent; the octree takes two threads of its own).
      std::future<CloudColors> coloring =
          std::async(std::launch::async, [&layer, mode] { return colorCloud(layer.cloud, mode, layer.color); });
      std::shared_ptr<inspector::PointOctree> octree;
      if (layer.cloud.size() > octree_threshold)
        octree = std::make_shared<inspector::PointOctree>(inspector::PointOctree::build(layer.cloud.points));
      const CloudColors colors = coloring.get();
      BuiltLayer& built = layers.emplace_back();
      built.ramp = colors.ramp;
      built.mode_used = colors.mode_used;
      if (colors.mode_used == ColorMode::ScanIndex) {
        std::vector<std::int32_t> values(layer.cloud.line.begin(), layer.cloud.line.end());
        std::sort(values.begin(), values.end());
        values.erase(std::unique(values.begin(), values.end()), values.end());
        if (values.size() > 10) values.resize(10);
        built.scan_values = std::move(values);
      }
      if (!octree) {
        built.polys.push_back(cloudPolyData(layer.cloud, colors.rgb, out.shift, nullptr));
        continue;
      }
      for (const inspector::OctreeNode& node : octree->nodes()) {
        if (cancel) return out;
        built.polys.push_back(cloudPolyData(layer.cloud, colors.rgb, out.shift, &node.indices));
      }
      built.octree = std::move(octree);
    }
  }
  out.build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace

// The GUI-thread time a progressive refinement frame aims at (its points follow the measured drawing rate).
constexpr double kRefineFrame_s = 0.012;
// The pieces of work the view spreads over the event loop (refinement frames, releases) wait this long for the
// next: a 0 ms timer is a posted event, which Qt may deliver in the same pass as the repaint the last piece
// asked for, with no input or timer handled in between.
constexpr int kYield_ms = 1;

struct SceneView::Impl {
  QVTKOpenGLNativeWidget* widget = nullptr;
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  std::vector<Ptr<vtkRenderer>> renderers;
  // The scenes set last (shared with their build job) and the scenes shown.
  std::shared_ptr<const std::vector<Scene>> scenes = std::make_shared<std::vector<Scene>>();
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  Bounds camera_bounds;  // of the scenes installed (built with them, off the GUI thread)
  ColorMode override_mode = ColorMode::Class;
  bool has_override_mode = false;
  float point_size_px = 0.0f;  // 0: each layer's own
  LodSettings lod;
  bool lod_on = false;
  CameraPreset preset = CameraPreset::ThreeQuarter;

  // What a layer name draws: a cloud layer's node actors (octree) or one actor, in one viewport.
  struct Part {
    std::size_t viewport = 0;
    bool cloud = false;
    std::shared_ptr<const inspector::PointOctree> octree;  // null: `actors` is one actor, drawn whole
    // Octree parts: one actor per node, made when the node is first chosen (null until then: a 10 M-point
    // scene has ~1600 nodes, and making all their actors at once held the GUI thread for ~0.17 s).
    std::vector<Ptr<vtkActor>> actors;
    std::vector<Ptr<vtkPolyData>> polys;  // cloud parts: each node's points (or the whole cloud's)
    float point_size_px = 2.0f;
    double opacity = 1.0;
    static Part whole(std::size_t viewport, Ptr<vtkActor> actor) {  // a part that is not a cloud: one actor
      Part part;
      part.viewport = viewport;
      part.actors.push_back(std::move(actor));
      return part;
    }
  };
  struct LayerActors {
    std::vector<Part> parts;
  };
  std::map<std::string, LayerActors> layers;
  // The renderers of replaced scenes, no longer drawn, their props removed and released a batch per event-loop
  // turn: a 10 M-point scene has hundreds of node actors, and releasing their GL buffers at once (which
  // RemoveRenderer does) held the GUI thread for ~0.1-0.5 s.
  struct RetiredRenderer {
    Ptr<vtkRenderer> renderer;
    std::vector<Ptr<vtkProp>> props;  // in the renderer's order: each removal finds its prop first
    std::size_t next = 0;
  };
  std::vector<RetiredRenderer> retired;
  bool releasing = false;
  std::map<std::string, bool> visible;  // per layer name of the scenes set last
  std::size_t drawn_points = 0;
  std::vector<std::pair<Part*, int>> order;  // the selected octree nodes, coarse first
  std::vector<Ptr<vtkProp>> overlays;        // legends, colour bars, captions
  std::uint64_t selection = 0;               // counts node choices: a refinement stops when it is not its own
  bool refining = false;
  bool warmed_up = false;  // the shaders compiled (warmUp, or a scene's first frame)
  int warm_up_tries = 0;
  bool first_frame = false;  // a new scene's first frame: with refinement on, only one frame's points

  std::uint64_t generation = 0;  // of the scenes set last
  std::uint64_t shown = 0;       // of the scenes installed
  bool keep_camera = false;      // the pending build keeps the camera (a recolouring, updateScene)
  std::shared_ptr<BuildJob> job;
  std::vector<std::pair<std::thread, std::shared_ptr<BuildJob>>> threads;

  vtkNew<vtkPointPicker> picker;
  bool measure_mode = false;
  std::optional<Eigen::Vector3d> measure_first;
  Ptr<vtkActor> measure_actor;
  int press_x = 0, press_y = 0;
  double build_s = 0.0, first_frame_s = 0.0;

  // The actor of node `id` of an octree part, made (and added to its viewport's renderer) on first use.
  vtkActor* nodeActor(Part& part, std::size_t id) {
    Ptr<vtkActor>& actor = part.actors[id];
    if (!actor) {
      actor = cloudActor(part.polys[id], point_size_px > 0.0f ? point_size_px : part.point_size_px, part.opacity);
      actor->SetVisibility(false);
      renderers[part.viewport]->AddActor(actor);
    }
    return actor;
  }

  // Joins the threads whose jobs are done (never blocks for long: a superseded job stops at its next check).
  void reap(bool all) {
    for (auto it = threads.begin(); it != threads.end();) {
      bool done = all;
      if (!done) {
        std::lock_guard<std::mutex> lock(it->second->mutex);
        done = it->second->done;
      }
      if (done) {
        it->first.join();
        it = threads.erase(it);
      } else {
        ++it;
      }
    }
  }
};

Status SceneView::LodSettings::validate() const {
  if (refine_points_per_frame > 0 && refine_points_per_frame < 1000)
    return Error("LodSettings.refine_points_per_frame: must be 0 or at least 1000");
  if (moving_budget_points < 1) return Error("LodSettings.moving_budget_points: must be at least 1");
  if (rest_budget_points < 1) return Error("LodSettings.rest_budget_points: must be at least 1");
  if (!(min_spacing_px >= 0.0)) return Error("LodSettings.min_spacing_px: must be >= 0");
  return Status::ok();
}

SceneView::SceneView(QWidget* parent) : QWidget(parent), impl_(std::make_unique<Impl>()) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  impl_->widget = new QVTKOpenGLNativeWidget(this);
  layout->addWidget(impl_->widget);
  impl_->window->SetMultiSamples(0);  // deterministic pixels for golden-image tests
  impl_->widget->setRenderWindow(impl_->window);
  impl_->picker->SetTolerance(0.005);

  vtkRenderWindowInteractor* interactor = impl_->window->GetInteractor();
  vtkNew<vtkInteractorStyleTrackballCamera> style;
  interactor->SetInteractorStyle(style);
  const auto observe = [this](vtkObject* subject, unsigned long event, auto handler) {
    vtkNew<vtkCallbackCommand> command;
    command->SetClientData(this);
    command->SetCallback(handler);
    subject->AddObserver(event, command);
  };
  observe(interactor, vtkCommand::StartInteractionEvent,
          [](vtkObject*, unsigned long, void* self, void*) { static_cast<SceneView*>(self)->setInteractiveLod(true); });
  // While the camera moves the moving budget follows it (a choice takes well under a millisecond).
  observe(style, vtkCommand::InteractionEvent, [](vtkObject*, unsigned long, void* self, void*) {
    auto* view = static_cast<SceneView*>(self);
    if (view->impl_->lod_on) view->selectNodes();
  });
  observe(interactor, vtkCommand::EndInteractionEvent,
          [](vtkObject*, unsigned long, void* self, void*) { static_cast<SceneView*>(self)->refine(); });
  observe(interactor, vtkCommand::LeftButtonPressEvent, [](vtkObject* caller, unsigned long, void* self, void*) {
    auto* view = static_cast<SceneView*>(self);
    const int* pos = static_cast<vtkRenderWindowInteractor*>(caller)->GetEventPosition();
    view->impl_->press_x = pos[0];
    view->impl_->press_y = pos[1];
  });
  observe(interactor, vtkCommand::LeftButtonReleaseEvent, [](vtkObject* caller, unsigned long, void* self, void*) {
    auto* view = static_cast<SceneView*>(self);
    const int* pos = static_cast<vtkRenderWindowInteractor*>(caller)->GetEventPosition();
    if (std::abs(pos[0] - view->impl_->press_x) > 2 || std::abs(pos[1] - view->impl_->press_y) > 2) return;
    // The interactor counts from the bottom left in device pixels; pickPoint takes widget pixels.
    const double ratio = view->devicePixelRatioF();
    const int height = view->impl_->window->GetSize()[1];
    view->pickPoint(static_cast<int>(pos[0] / ratio), static_cast<int>((height - 1 - pos[1]) / ratio));
  });
}

void SceneView::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  if (!impl_->warmed_up) QTimer::singleShot(0, this, &SceneView::warmUp);
}

void SceneView::warmUp() {
  Impl& d = *impl_;
  if (d.warmed_up) return;
  if (!d.renderers.empty()) {  // a scene came first and compiled them
    d.warmed_up = true;
    return;
  }
  if (!d.window->GetReadyForRendering()) {  // the widget's GL context is made at its first paint
    if (++d.warm_up_tries < 250) QTimer::singleShot(20, this, &SceneView::warmUp);
    return;
  }
  d.warmed_up = true;
  // A small scene of every kind of layer, shown through the same path as any scene but in a frame that is not
  // shown: Mesa compiles the shaders of each kind of prop, and FreeType loads its fonts, at their first frame
  // (0.1-0.25 s under the software renderer), which would otherwise stall the first scene.
  auto warm = std::make_shared<std::vector<Scene>>(1);
  Scene& scene = warm->front();
  scene.title = "The quick brown fox: 0123456789";
  scene.notes = {"(scan) points, m: -.,%"};
  CloudLayer cloud;  // a grid of 50 k points: a frame of a few points leaves part of the first real frame's cost
  cloud.name = "cloud";
  cloud.legend = "ground";
  for (int i = 0; i < 50'000; ++i) cloud.cloud.points.emplace_back((i % 250) / 250.0, (i / 250) / 200.0, 0.0);
  cloud.color_mode = ColorMode::Height;
  scene.clouds.push_back(std::move(cloud));
  const std::vector<Eigen::Vector3d> corners = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0),
                                                Eigen::Vector3d(0, 1, 0)};
  PolylineLayer line;
  line.name = "line";
  line.legend = "path";
  line.points = corners;
  scene.polylines.push_back(line);
  MarkerLayer marker;
  marker.name = "marker";
  marker.legend = "robot";
  marker.points = {corners.front()};
  scene.markers.push_back(marker);
  SurfaceLayer surface;
  surface.name = "surface";
  surface.legend = "terrain";
  surface.vertices = corners;
  surface.triangles = {{0, 1, 2}};
  surface.values = {0.0, 0.5, 1.0};
  surface.value_title = "slope (deg)";
  scene.surfaces.push_back(surface);
  std::atomic<bool> cancel{false};
  BuiltScenes built = buildScenes(*warm, std::nullopt, d.lod.octree_threshold_points, cancel);
  std::shared_ptr<const std::vector<Scene>> scenes = std::move(warm);
  std::swap(d.scenes, scenes);
  const SceneView::Timings timings{d.build_s, d.first_frame_s};
  d.window->SetSwapBuffers(false);
  showBuilt(std::move(built), false, 0);
  d.window->SetSwapBuffers(true);
  retireShown();
  std::swap(d.scenes, scenes);
  d.build_s = timings.build_s;
  d.first_frame_s = timings.first_frame_s;
}

bool SceneView::warmedUp() const { return impl_->warmed_up; }

SceneView::~SceneView() {
  for (auto& entry : impl_->threads) entry.second->cancel = true;
  impl_->reap(true);
}

void SceneView::setScene(Scene scene) {
  auto scenes = std::make_shared<std::vector<Scene>>();
  scenes->push_back(std::move(scene));
  impl_->scenes = std::move(scenes);
  impl_->preset = impl_->scenes->front().camera;
  startBuild(false);
}

void SceneView::updateScene(Scene scene) {
  if (impl_->renderers.empty() || impl_->scenes->size() != 1) return setScene(std::move(scene));
  auto scenes = std::make_shared<std::vector<Scene>>();
  scenes->push_back(std::move(scene));
  impl_->scenes = std::move(scenes);
  startBuild(true);
}

void SceneView::setSplitScenes(Scene left, Scene right) {
  auto scenes = std::make_shared<std::vector<Scene>>();
  scenes->push_back(std::move(left));
  scenes->push_back(std::move(right));
  impl_->scenes = std::move(scenes);
  impl_->preset = impl_->scenes->front().camera;
  startBuild(false);
}

void SceneView::setCloud(PointCloud cloud, ColorMode mode) {
  Scene scene;
  CloudLayer layer;
  layer.name = "cloud";
  layer.cloud = std::move(cloud);
  layer.color_mode = mode;
  scene.clouds.push_back(std::move(layer));
  scene.show_legend = false;
  impl_->has_override_mode = false;
  setScene(std::move(scene));
}

const std::vector<Scene>& SceneView::scenes() const { return *impl_->scenes; }

void SceneView::setCloudColorMode(ColorMode mode) {
  impl_->override_mode = mode;
  impl_->has_override_mode = true;
  // Keep the camera (and the layer toggles): recolouring is not a new scene.
  startBuild(true);
}

void SceneView::setPointSize(float size_px) {
  impl_->point_size_px = size_px;
  for (auto& [name, layer] : impl_->layers)
    for (auto& part : layer.parts)
      if (part.cloud)
        for (auto& actor : part.actors)
          if (actor) actor->GetProperty()->SetPointSize(size_px);
  if (!building()) refine();  // the rest budget, progressively: a one-shot frame held the GUI thread 0.4 s
}

void SceneView::setLayerVisible(const std::string& name, bool visible) {
  auto it = impl_->visible.find(name);
  if (it == impl_->visible.end()) return;
  it->second = visible;
  if (building()) return;
  refine();  // the node choice for the layers shown, drawn progressively
}

bool SceneView::isLayerVisible(const std::string& name) const {
  auto it = impl_->visible.find(name);
  return it != impl_->visible.end() && it->second;
}

void SceneView::setLodSettings(const LodSettings& settings) {
  if (Status s = settings.validate(); !s) throw std::invalid_argument(s.message());
  impl_->lod = settings;
}

SceneView::LodSettings SceneView::lodSettings() const { return impl_->lod; }

void SceneView::setLodThreshold(std::size_t points) { impl_->lod.octree_threshold_points = points; }

void SceneView::setInteractiveLod(bool on) {
  impl_->lod_on = on;
  selectNodes();
}

std::size_t SceneView::drawnPoints() const { return impl_->drawn_points; }

bool SceneView::building() const { return impl_->shown != impl_->generation; }

void SceneView::selectNodes() {
  Impl& d = *impl_;
  ++d.selection;
  if (d.refining) {
    d.refining = false;
    d.window->SetSwapBuffers(true);
    for (auto& renderer : d.renderers) {
      renderer->SetErase(true);
      renderer->SetPreserveDepthBuffer(false);
    }
    for (auto& prop : d.overlays) prop->SetVisibility(true);
    if (d.measure_actor) d.measure_actor->SetVisibility(true);
  }
  d.order.clear();
  d.drawn_points = 0;
  inspector::OctreeSelectionSettings settings;
  settings.budget_points = d.lod_on ? d.lod.moving_budget_points : d.lod.rest_budget_points;
  if (d.first_frame && d.lod.refine_points_per_frame > 0)
    settings.budget_points = std::min(settings.budget_points, d.lod.refine_points_per_frame);
  settings.min_spacing_px = d.lod.min_spacing_px;
  for (auto& [name, layer] : d.layers) {
    auto vis = d.visible.find(name);
    const bool on = vis == d.visible.end() || vis->second;
    for (Impl::Part& part : layer.parts) {
      if (!part.octree) {
        for (auto& actor : part.actors) actor->SetVisibility(on);
        if (on && part.cloud)
          for (auto& actor : part.actors)
            d.drawn_points += static_cast<std::size_t>(
                vtkPolyData::SafeDownCast(actor->GetMapper()->GetInput())->GetNumberOfPoints());
        continue;
      }
      for (auto& actor : part.actors)
        if (actor) actor->SetVisibility(false);
      if (!on) continue;
      vtkRenderer* renderer = d.renderers[part.viewport];
      vtkCamera* camera = renderer->GetActiveCamera();
      const int* size = renderer->GetSize();
      inspector::OctreeCamera cam;
      double eye[3];
      camera->GetPosition(eye);
      cam.eye = Eigen::Vector3d(eye[0], eye[1], eye[2]) + d.shift;
      cam.view_angle_deg = camera->GetViewAngle();
      cam.viewport_height_px = std::max(1, size[1]);
      cam.parallel = camera->GetParallelProjection() != 0;
      cam.parallel_scale_m = camera->GetParallelScale();
      // VTK's frustum planes (inward normals, left right bottom top near far) in the shifted frame, moved to
      // the octree's: n.(p - shift) + d = n.p + (d - n.shift). Near and far follow the visible props' bounds,
      // which the choice itself changes, so only the four side planes cull.
      double planes[24];
      camera->GetFrustumPlanes(static_cast<double>(std::max(1, size[0])) / std::max(1, size[1]), planes);
      for (int k = 0; k < 4; ++k) {  // planes 4 and 5 stay zero: they cull nothing
        const Eigen::Vector3d n(planes[4 * k], planes[4 * k + 1], planes[4 * k + 2]);
        cam.planes[static_cast<std::size_t>(k)] =
            Eigen::Vector4d(n.x(), n.y(), n.z(), planes[4 * k + 3] - n.dot(d.shift));
      }
      for (const int id : inspector::selectOctreeNodes(*part.octree, cam, settings)) {
        d.nodeActor(part, static_cast<std::size_t>(id))->SetVisibility(true);
        d.order.emplace_back(&part, id);
        d.drawn_points += part.octree->nodes()[static_cast<std::size_t>(id)].indices.size();
      }
    }
  }
}

void SceneView::startBuild(bool keep_camera) {
  Impl& d = *impl_;
  d.reap(false);
  if (d.job) d.job->cancel = true;
  // A recolouring or an update keeps the camera, unless it supersedes a new scene that has not been shown yet.
  d.keep_camera = keep_camera && (!building() || d.keep_camera);
  if (!keep_camera) {
    d.visible.clear();
    for (const Scene& scene : *d.scenes) {
      for (const auto& l : scene.clouds) d.visible[l.name] = true;
      for (const auto& l : scene.polylines) d.visible[l.name] = true;
      for (const auto& l : scene.markers) d.visible[l.name] = true;
      for (const auto& l : scene.surfaces) d.visible[l.name] = true;
      for (const auto& l : scene.bands) d.visible[l.name] = true;
    }
  }
  auto job = std::make_shared<BuildJob>();
  job->generation = ++d.generation;
  d.job = job;
  const std::optional<ColorMode> mode = d.has_override_mode ? std::optional<ColorMode>(d.override_mode) : std::nullopt;
  QPointer<SceneView> self(this);
  d.threads.emplace_back(std::thread([job, scenes = d.scenes, mode, threshold = d.lod.octree_threshold_points, self] {
                           BuiltScenes built = buildScenes(*scenes, mode, threshold, job->cancel);
                           {
                             std::lock_guard<std::mutex> lock(job->mutex);
                             if (!job->cancel) job->result = std::move(built);
                             job->done = true;
                           }
                           job->cv.notify_all();
                           // Queued to the GUI thread; dropped when the view is gone (its destructor joins this thread
                           // first).
                           QMetaObject::invokeMethod(
                               self.data(),
                               [self, generation = job->generation] {
                                 if (self) self->install(generation);
                               },
                               Qt::QueuedConnection);
                         }),
                         job);
}

bool SceneView::waitUntilBuilt(double timeout_s) {
  Impl& d = *impl_;
  if (!building()) return true;
  {
    std::unique_lock<std::mutex> lock(d.job->mutex);
    if (!d.job->cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return d.job->done; })) return false;
  }
  install(d.job->generation);
  return !building();
}

void SceneView::releaseRetired() {
  Impl& d = *impl_;
  if (d.releasing || d.retired.empty()) return;
  d.releasing = true;
  QTimer::singleShot(kYield_ms, this, [this] {
    Impl& d = *impl_;
    d.releasing = false;
    d.window->MakeCurrent();  // the GL buffers belong to the widget's context
    // About 100 k points a batch (a node holds ~6 k on average): a few milliseconds each.
    std::size_t points = 0;
    while (!d.retired.empty() && points < 100'000) {
      Impl::RetiredRenderer& r = d.retired.front();
      if (r.next == r.props.size()) {
        d.window->RemoveRenderer(r.renderer);  // empty now: nothing left to release at once
        d.retired.erase(d.retired.begin());
        continue;
      }
      Ptr<vtkProp> prop = std::move(r.props[r.next++]);
      if (auto* actor = vtkActor::SafeDownCast(prop)) {
        vtkDataSet* data = actor->GetMapper() ? actor->GetMapper()->GetInput() : nullptr;
        points += data ? static_cast<std::size_t>(data->GetNumberOfPoints()) : 1000;
      }
      r.renderer->RemoveViewProp(prop);
      prop->ReleaseGraphicsResources(d.window);
    }
    if (!d.retired.empty()) releaseRetired();
  });
}

void SceneView::install(std::uint64_t generation) {
  Impl& d = *impl_;
  if (generation != d.generation || d.shown == generation) return;  // superseded, or shown already
  std::optional<BuiltScenes> built;
  {
    std::lock_guard<std::mutex> lock(d.job->mutex);
    if (!d.job->done) return;
    built = std::move(d.job->result);
  }
  d.reap(false);
  if (!built) return;
  d.shown = generation;
  const bool keep_camera = d.keep_camera && !d.renderers.empty();
  d.keep_camera = false;
  showBuilt(std::move(*built), keep_camera, generation);
}

void SceneView::retireShown() {
  Impl& d = *impl_;
  // The shown renderers stop drawing and are taken down over the next event-loop turns (releaseRetired).
  for (auto& renderer : d.renderers) {
    renderer->DrawOff();
    renderer->InteractiveOff();
    Impl::RetiredRenderer retired;
    retired.renderer = renderer;
    vtkPropCollection* props = renderer->GetViewProps();
    vtkCollectionSimpleIterator it;
    props->InitTraversal(it);
    while (vtkProp* prop = props->GetNextProp(it)) retired.props.emplace_back(prop);
    d.retired.push_back(std::move(retired));
  }
  d.renderers.clear();
  // The retired renderers hold the actors; the rest of the old layers (the nodes' point arrays, ~300 MB for
  // 10 M points, and the octrees) is freed on a worker thread: freeing it here held the GUI thread ~150 ms.
  for (auto& entry : d.layers)
    for (Impl::Part& part : entry.second.parts) part.actors.clear();
  if (!d.layers.empty()) {
    auto old = std::make_shared<decltype(d.layers)>(std::move(d.layers));
    auto job = std::make_shared<BuildJob>();
    d.threads.emplace_back(std::thread([job, old = std::move(old)]() mutable {
                             old.reset();
                             std::lock_guard<std::mutex> lock(job->mutex);
                             job->done = true;
                           }),
                           job);
  }
  d.layers.clear();
  releaseRetired();
}

void SceneView::showBuilt(BuiltScenes built_scenes, bool keep_camera, std::uint64_t generation) {
  Impl& d = *impl_;
  const BuiltScenes* built = &built_scenes;
  vtkNew<vtkCamera> saved;
  if (keep_camera) saved->DeepCopy(d.renderers.front()->GetActiveCamera());
  retireShown();
  d.order.clear();
  d.overlays.clear();
  d.refining = false;
  d.measure_actor = nullptr;
  d.measure_first.reset();
  // A kept camera stays put in the world: the new scene's shift may differ (a live map grows).
  const Eigen::Vector3d shift_change = d.shift - built->shift;
  d.shift = built->shift;
  d.camera_bounds = built->camera_bounds;
  const std::vector<Scene>& scenes = *d.scenes;

  const std::size_t n = scenes.size();
  const int* view_size = d.window->GetSize();
  const int view_height = std::max(1, view_size[1]);
  for (std::size_t v = 0; v < n; ++v) {
    const Scene& scene = scenes[v];
    auto renderer = sceneRenderer();
    renderer->SetViewport(static_cast<double>(v) / n, 0.0, static_cast<double>(v + 1) / n, 1.0);
    if (v > 0) renderer->SetActiveCamera(d.renderers.front()->GetActiveCamera());
    d.window->AddRenderer(renderer);
    d.renderers.push_back(renderer);

    auto legend = Ptr<vtkLegendBoxActor>::New();
    std::vector<std::pair<std::string, Rgb>> legend_entries;
    Ptr<vtkScalarBarActor> bar;

    for (std::size_t c = 0; c < scene.clouds.size(); ++c) {
      const CloudLayer& layer = scene.clouds[c];
      const BuiltLayer& data = built->layers[v][c];
      const ColorMode mode =
          d.has_override_mode && layer.color_mode != ColorMode::Fixed ? d.override_mode : layer.color_mode;
      Impl::Part part;
      part.viewport = v;
      part.cloud = true;
      part.octree = data.octree;
      part.point_size_px = layer.point_size_px;
      part.opacity = layer.opacity;
      part.polys = data.polys;
      part.actors.resize(data.polys.size());
      if (!part.octree) d.nodeActor(part, 0)->SetVisibility(true);
      d.layers[layer.name].parts.push_back(std::move(part));
      if (!layer.legend.empty()) {
        if (data.mode_used == ColorMode::Class) {
          legend_entries.emplace_back(layer.legend + ": ground", palette::kGround);
          legend_entries.emplace_back(layer.legend + ": non-ground", palette::kNonGround);
        } else if (data.mode_used == ColorMode::ScanIndex) {
          for (std::int32_t value : data.scan_values)
            legend_entries.emplace_back(layer.legend + ": scan " + std::to_string(value),
                                        palette::category(std::max(value, 0)));
        } else {
          legend_entries.emplace_back(layer.legend, mode == ColorMode::Fixed ? layer.color : palette::ramp(0.6));
        }
      }
      if (!bar && scene.show_color_bar && data.ramp) {
        bar = Ptr<vtkScalarBarActor>::New();
        bar->SetLookupTable(rampTable(data.ramp->lo, data.ramp->hi, data.ramp->grey));
        bar->SetTitle(data.ramp->title.c_str());
      }
    }
    for (const SurfaceLayer& layer : scene.surfaces) {
      const auto table = surfaceTable(layer);
      auto actor =
          surfaceActor(surfacePolyData(layer, d.shift), table, layer.value_min, layer.value_max, layer.opacity);
      renderer->AddActor(actor);
      d.layers[layer.name].parts.push_back(Impl::Part::whole(v, actor));
      if (!layer.legend.empty()) legend_entries.emplace_back(layer.legend, palette::ramp(0.5));
      if (!layer.nan_legend.empty() &&
          std::any_of(layer.values.begin(), layer.values.end(), [](double x) { return std::isnan(x); }))
        legend_entries.emplace_back(layer.nan_legend, layer.nan_color);
      if (scene.show_color_bar) {
        bar = Ptr<vtkScalarBarActor>::New();
        bar->SetLookupTable(table);
        bar->SetTitle(layer.value_title.c_str());
      }
    }
    const auto add_lines = [&](const std::string& name, Ptr<vtkPolyData> lines, const Rgb& color, double radius_m) {
      auto actor = tubeActor(std::move(lines), color, radius_m);
      renderer->AddActor(actor);
      d.layers[name].parts.push_back(Impl::Part::whole(v, actor));
    };
    for (const BandLayer& layer : scene.bands) {
      auto actor = bandActor(bandPolyData(layer, d.shift), layer.color, layer.opacity);
      renderer->AddActor(actor);
      d.layers[layer.name].parts.push_back(Impl::Part::whole(v, actor));
      if (!layer.legend.empty()) legend_entries.emplace_back(layer.legend, layer.color);
    }
    for (const PolylineLayer& layer : scene.polylines) {
      add_lines(layer.name, polylinePolyData(layer.points, layer.dashed, d.shift), layer.color, layer.radius_m);
      if (!layer.legend.empty()) legend_entries.emplace_back(layer.legend, layer.color);
    }
    for (const MarkerLayer& layer : scene.markers) {
      add_lines(layer.name, markerPolyData(layer, d.shift), layer.color, 0.03);
      if (!layer.legend.empty()) legend_entries.emplace_back(layer.legend, layer.color);
    }

    if (scene.show_legend && !legend_entries.empty()) {
      legend->SetNumberOfEntries(static_cast<int>(legend_entries.size()));
      const auto symbol = swatch();
      for (std::size_t i = 0; i < legend_entries.size(); ++i) {
        const Rgb& c = legend_entries[i].second;
        double rgb[3] = {c.r / 255.0, c.g / 255.0, c.b / 255.0};
        legend->SetEntry(static_cast<int>(i), symbol, legend_entries[i].first.c_str(), rgb);
      }
      legend->UseBackgroundOn();
      legend->SetBackgroundColor(0.05, 0.06, 0.08);
      legend->SetBackgroundOpacity(0.75);
      legend->BorderOff();
      legend->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
      legend->GetPosition2Coordinate()->SetCoordinateSystemToNormalizedViewport();
      // Sized in pixels per entry (the text scales to fit the box): about 20 px lines whatever the view size.
      const double width_px = std::max(1, view_size[0]) / static_cast<double>(n);
      const double line_px = 1.4 * fontSize(view_height, 15);
      const double h = std::min(line_px * legend_entries.size() / view_height, 0.5);
      std::size_t longest = 0;
      for (const auto& e : legend_entries) longest = std::max(longest, e.first.size());
      const double w = std::min((2.0 * line_px + 0.55 * line_px * longest) / width_px, 0.6);
      legend->SetPosition(0.99 - w, 0.02);
      legend->SetPosition2(w, h);
      styleText(legend->GetEntryTextProperty(), 14);
      renderer->AddViewProp(legend);
      d.overlays.push_back(legend);
    }
    if (bar) {
      bar->SetNumberOfLabels(5);
      bar->SetMaximumWidthInPixels(90);
      bar->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
      bar->SetPosition(0.02, 0.05);
      bar->SetWidth(0.08);
      bar->SetHeight(0.45);
      styleText(bar->GetTitleTextProperty(), fontSize(view_height, 14));
      styleText(bar->GetLabelTextProperty(), fontSize(view_height, 12));
      bar->SetLabelFormat("%.2f");
      renderer->AddViewProp(bar);
      d.overlays.push_back(bar);
    }
    std::string caption = scene.title;
    for (const std::string& note : scene.notes) caption += "\n" + note;
    if (!caption.empty()) {
      auto text = Ptr<vtkTextActor>::New();
      text->SetInput(caption.c_str());
      styleText(text->GetTextProperty(), fontSize(view_height, 16));
      text->GetTextProperty()->SetVerticalJustificationToTop();
      text->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
      text->SetPosition(0.015, 0.975);
      renderer->AddViewProp(text);
      d.overlays.push_back(text);
    }
  }
  // A large cloud shows the moving budget first, then the rest budget from the event loop: the first frame
  // comes after a fraction of the full frame's time.
  bool any_octree = false;
  for (const auto& entry : d.layers)
    for (const auto& part : entry.second.parts) any_octree = any_octree || part.octree != nullptr;
  d.lod_on = any_octree;
  d.build_s = built->build_s;
  const auto render_start = std::chrono::steady_clock::now();
  d.first_frame = true;
  // A refined scene draws its overlays (legend, colour bar, caption: text the first frame rasterizes) with
  // its last refinement frame: the first frame stays short.
  if (any_octree && d.lod.refine_points_per_frame > 0)
    for (auto& prop : d.overlays) prop->SetVisibility(false);
  if (keep_camera) {
    vtkCamera* camera = d.renderers.front()->GetActiveCamera();
    camera->DeepCopy(saved);
    Eigen::Vector3d position, focal;
    camera->GetPosition(position.data());
    camera->GetFocalPoint(focal.data());
    position += shift_change;
    focal += shift_change;
    camera->SetPosition(position.data());
    camera->SetFocalPoint(focal.data());
    for (auto& renderer : d.renderers) renderer->ResetCameraClippingRange();
    selectNodes();
    d.window->Render();
  } else {
    setCameraPreset(d.preset);
  }
  d.window->WaitForCompletion();
  d.first_frame = false;
  d.first_frame_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - render_start).count();
  if (any_octree && generation > 0) {
    QTimer::singleShot(kYield_ms, this, [this, generation] {
      if (impl_->lod_on && impl_->shown == generation) refine();
    });
  }
}

void SceneView::refine() {
  Impl& d = *impl_;
  d.lod_on = false;
  selectNodes();
  const std::size_t first = d.lod.refine_points_per_frame;
  bool translucent = false;
  for (auto& [name, layer] : d.layers)
    for (auto& part : layer.parts)
      for (auto& actor : part.actors) translucent = translucent || (actor && actor->GetProperty()->GetOpacity() < 1.0);
  // Translucent props need their draw order (depth peeling): those scenes are drawn in one frame.
  if (first == 0 || d.drawn_points <= first || translucent) {
    d.window->Render();
    return;
  }
  // Frames of the chosen nodes, coarse first. The first frame clears and draws the scene's other props with
  // the first `first` points; each next one draws only its nodes over the last frame's colour and depth (no
  // clear), as many points as the last frames drew in about kRefineFrame_s; a last one draws the overlays,
  // which a one-shot frame draws after the geometry.
  struct Progress {
    std::vector<std::pair<Impl::Part*, int>> order;
    std::size_t next = 0;          // the first node of `order` not drawn yet
    std::vector<vtkActor*> shown;  // the nodes of the last frame
    double points_per_s = 0.0;     // measured on the frames so far
  };
  auto progress = std::make_shared<Progress>();
  progress->order = d.order;
  const auto take = [](Progress& p, std::size_t budget) {
    std::size_t points = 0;
    while (p.next < p.order.size() && (points == 0 || points < budget)) {
      auto [part, id] = p.order[p.next++];
      points += part->octree->nodes()[static_cast<std::size_t>(id)].indices.size();
      p.shown.push_back(part->actors[static_cast<std::size_t>(id)]);
    }
    return points;
  };
  for (const auto& [part, id] : d.order) part->actors[static_cast<std::size_t>(id)]->SetVisibility(false);
  const std::size_t first_points = take(*progress, first);
  for (vtkActor* actor : progress->shown) actor->SetVisibility(true);
  for (auto& prop : d.overlays) prop->SetVisibility(false);
  d.refining = true;
  d.window->Render();
  const std::uint64_t selection = d.selection;
  auto step = std::make_shared<std::function<void(bool)>>();
  *step = [this, progress, take, first_points, selection,
           weak = std::weak_ptr<std::function<void(bool)>>(step)](bool second) {
    Impl& v = *impl_;
    if (v.selection != selection || !v.refining) return;  // superseded by a new choice (camera, scene)
    Progress& p = *progress;
    if (second) {
      for (auto& [name, layer] : v.layers)
        for (auto& part : layer.parts)
          for (auto& actor : part.actors)
            if (actor) actor->SetVisibility(false);
      if (v.measure_actor) v.measure_actor->SetVisibility(false);
      for (auto& renderer : v.renderers) {
        renderer->SetErase(false);
        renderer->SetPreserveDepthBuffer(true);
      }
    } else {
      for (vtkActor* actor : p.shown) actor->SetVisibility(false);
    }
    p.shown.clear();
    const bool last = p.next == p.order.size();
    std::size_t points = 0;
    if (!last) {
      const double rate = p.points_per_s > 0.0 ? p.points_per_s : static_cast<double>(first_points) / kRefineFrame_s;
      points = take(p, static_cast<std::size_t>(std::clamp(rate * kRefineFrame_s, 5'000.0, 5'000'000.0)));
      for (vtkActor* actor : p.shown) actor->SetVisibility(true);
    } else {
      for (auto& prop : v.overlays) prop->SetVisibility(true);
    }
    // Between two frames the GL context's depth test is found off while VTK's state cache still says on (a
    // cleared frame turns it on again; a frame drawn over the last one does not): without this, the points of
    // this frame covered nearer ones of the earlier frames. Record the true state, then ask for the test.
    v.window->MakeCurrent();
    v.window->GetState()->Reset();
    v.window->GetState()->vtkglEnable(GL_DEPTH_TEST);
    v.window->GetState()->vtkglDepthMask(GL_TRUE);
    // Only the last frame is shown: the frames before it build the picture in VTK's render buffer, and
    // showing each (two full-window copies and the window's composition) doubled their cost.
    v.window->SetSwapBuffers(last);
    const auto start = std::chrono::steady_clock::now();
    v.window->Render();
    v.window->WaitForCompletion();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!last) {
      // The rate for the next frame: the smoothed one, or this frame's when lower (a frame's cost grows faster
      // than its points under Mesa's software renderer: aiming low keeps every frame short).
      const double rate = static_cast<double>(points) / std::max(seconds, 1e-4);
      p.points_per_s = p.points_per_s > 0.0 ? std::min(rate, 0.5 * (p.points_per_s + rate)) : rate;
      if (auto next = weak.lock()) QTimer::singleShot(kYield_ms, this, [next] { (*next)(false); });
      return;
    }
    // Back to the state of a one-shot frame of the same nodes: the next render draws the same image.
    selectNodes();
  };
  QTimer::singleShot(kYield_ms, this, [step] { (*step)(true); });
}

bool SceneView::refining() const { return impl_->refining; }

bool SceneView::waitUntilDrawn(double timeout_s) {
  const auto start = std::chrono::steady_clock::now();
  const auto left = [&] {
    return timeout_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  if (!waitUntilBuilt(timeout_s)) return false;
  // The refinement starts from a timer after the first frame: until then the moving budget is shown.
  while (showsDecimatedCopy() || refining() || building()) {
    if (left() <= 0.0) return false;
    QApplication::processEvents(QEventLoop::AllEvents, 20);
  }
  return true;
}

void SceneView::setCameraPreset(CameraPreset preset) {
  impl_->preset = preset;
  if (impl_->renderers.empty() || building()) return;  // install() applies it
  vtkRenderer* renderer = impl_->renderers.front();
  vtkCamera* camera = renderer->GetActiveCamera();
  const Bounds& bounds = impl_->camera_bounds;
  const Eigen::Vector3d center = bounds.center() - impl_->shift;
  const std::vector<Eigen::Vector3d>& path = impl_->scenes->front().path;
  // Heading of the path's start (ThreeQuarter) and end (FollowPath), in the x-y plane.
  const auto heading = [&](bool at_end) -> Eigen::Vector3d {
    if (path.size() < 2) return Eigen::Vector3d(1, 0, 0);
    const Eigen::Vector3d a = at_end ? path[path.size() - 2] : path.front();
    const Eigen::Vector3d b = at_end ? path.back() : path[1];
    Eigen::Vector3d d(b.x() - a.x(), b.y() - a.y(), 0.0);
    for (std::size_t k = 2; d.norm() < 0.5 && k < path.size(); ++k) {
      const Eigen::Vector3d& c = at_end ? path[path.size() - 1 - k] : path[k];
      d = at_end ? Eigen::Vector3d(path.back() - c) : Eigen::Vector3d(c - path.front());
      d.z() = 0.0;
    }
    return d.norm() > 1e-9 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d(1, 0, 0);
  };
  camera->SetFocalPoint(center.data());
  switch (preset) {
    case CameraPreset::Top:
      camera->SetPosition(center.x(), center.y(), center.z() + 10.0);
      camera->SetViewUp(0.0, 1.0, 0.0);
      break;
    case CameraPreset::Side:
      camera->SetPosition(center.x(), center.y() - 10.0, center.z());
      camera->SetViewUp(0.0, 0.0, 1.0);
      break;
    case CameraPreset::ThreeQuarter: {
      const Eigen::Vector3d h = heading(false);
      const Eigen::Vector3d left(-h.y(), h.x(), 0.0);
      const Eigen::Vector3d eye = center - 1.6 * h - 0.6 * left + Eigen::Vector3d(0, 0, 1.3);
      camera->SetPosition(eye.data());
      camera->SetViewUp(0.0, 0.0, 1.0);
      break;
    }
    case CameraPreset::FollowPath: {
      const Eigen::Vector3d h = heading(true);
      const Eigen::Vector3d end = (path.empty() ? bounds.center() : path.back()) - impl_->shift;
      const Eigen::Vector3d eye = end - 4.0 * h + Eigen::Vector3d(0, 0, 2.5);
      const Eigen::Vector3d look = end + 4.0 * h;
      camera->SetPosition(eye.data());
      camera->SetFocalPoint(look.data());
      camera->SetViewUp(0.0, 0.0, 1.0);
      camera->SetViewAngle(60.0);
      selectNodes();
      renderer->ResetCameraClippingRange();
      redraw();
      return;
    }
  }
  camera->SetViewAngle(30.0);
  if (bounds.valid()) {
    const Eigen::Vector3d lo = bounds.lo - impl_->shift, hi = bounds.hi - impl_->shift;
    double box[6] = {lo.x(), hi.x(), lo.y(), hi.y(), lo.z(), hi.z()};
    renderer->ResetCamera(box);
  } else {
    renderer->ResetCamera();
  }
  camera->Zoom(preset == CameraPreset::ThreeQuarter ? 1.35 : 1.1);
  selectNodes();
  renderer->ResetCameraClippingRange();
  redraw();
}

void SceneView::redraw() {
  // A new scene's first frame is drawn at once (the refinement follows it); any other frame of the rest budget
  // is drawn progressively.
  if (impl_->first_frame || impl_->lod_on)
    impl_->window->Render();
  else
    refine();
}

std::optional<Eigen::Vector3d> SceneView::pickPoint(int x, int y) {
  Impl& d = *impl_;
  waitUntilBuilt(kWaitForBuild_s);
  if (d.renderers.empty()) return std::nullopt;
  const double ratio = devicePixelRatioF();
  const int height = d.window->GetSize()[1];
  const double px = x * ratio, py = height - 1 - y * ratio;
  vtkRenderer* renderer = nullptr;
  for (auto& r : d.renderers)
    if (r->IsInViewport(static_cast<int>(px), static_cast<int>(py))) renderer = r;
  if (!renderer) return std::nullopt;
  if (d.picker->Pick(px, py, 0.0, renderer) == 0 || d.picker->GetPointId() < 0) return std::nullopt;
  // The picked actor's own point (single precision), back to the world frame. Clouds are exact to float
  // rounding of the shifted coordinates.
  double p[3];
  d.picker->GetDataSet()->GetPoint(d.picker->GetPointId(), p);
  const Eigen::Vector3d p_W = Eigen::Vector3d(p[0], p[1], p[2]) + d.shift;
  emit pointPicked(p_W.x(), p_W.y(), p_W.z());
  if (d.measure_mode) {
    if (!d.measure_first) {
      d.measure_first = p_W;
    } else {
      if (d.measure_actor) d.renderers.front()->RemoveActor(d.measure_actor);
      auto mapper = Ptr<vtkPolyDataMapper>::New();
      mapper->SetInputData(polylinePolyData({*d.measure_first, p_W}, false, d.shift));
      d.measure_actor = Ptr<vtkActor>::New();
      d.measure_actor->SetMapper(mapper);
      d.measure_actor->GetProperty()->SetLineWidth(3.0f);
      setColor(d.measure_actor->GetProperty(), Rgb{255, 255, 0});
      renderer->AddActor(d.measure_actor);
      const double distance = (p_W - *d.measure_first).norm();
      d.measure_first.reset();
      d.window->Render();
      emit distanceMeasured(distance);
    }
  }
  return p_W;
}

void SceneView::setMeasureMode(bool on) {
  impl_->measure_mode = on;
  impl_->measure_first.reset();
}

bool SceneView::measureMode() const { return impl_->measure_mode; }

Eigen::Vector3d SceneView::shift() const { return impl_->shift; }

double SceneView::renderNow() {
  waitUntilBuilt(kWaitForBuild_s);
  const auto start = std::chrono::steady_clock::now();
  impl_->window->Render();
  impl_->window->WaitForCompletion();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

SceneView::Timings SceneView::lastTimings() const { return {impl_->build_s, impl_->first_frame_s}; }

bool SceneView::showsDecimatedCopy() const { return impl_->lod_on; }

Status SceneView::saveScreenshot(const std::filesystem::path& png, bool render) {
  if (!waitUntilBuilt(kWaitForBuild_s)) return Error(png.string() + ": the scene did not finish building");
  if (render) {
    setInteractiveLod(false);  // screenshots draw the rest budget
    impl_->window->Render();
  }
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(impl_->window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->SetShouldRerender(render);
  grab->Update();
  // Encoded in memory, then written atomically: a failure leaves no partial file and an existing one intact.
  vtkNew<vtkPNGWriter> writer;
  writer->WriteToMemoryOn();
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  vtkUnsignedCharArray* bytes = writer->GetResult();
  if (writer->GetErrorCode() != 0 || bytes == nullptr || bytes->GetNumberOfValues() == 0)
    return Error(png.string() + ": cannot encode the screenshot as PNG");
  return writeFileAtomically(png, std::string_view(reinterpret_cast<const char*>(bytes->GetPointer(0)),
                                                   static_cast<std::size_t>(bytes->GetNumberOfValues())));
}

Status renderScenesToPng(std::vector<Scene> scenes, int width, int height, const std::filesystem::path& png) {
  using LodSettings = SceneView::LodSettings;
  if (scenes.empty() || scenes.size() > 2) return Error(png.string() + ": nothing to render");
  SceneView view;
  view.setFixedSize(width, height);
  view.show();
  QApplication::processEvents();
  // One frame, so no octree: drawing every point once (1.5 s for 10 M points on llvmpipe) costs less than
  // building the octree (3 s or more), and the image is exact.
  LodSettings lod;
  lod.octree_threshold_points = std::numeric_limits<std::size_t>::max();
  view.setLodSettings(lod);
  if (scenes.size() == 1)
    view.setScene(std::move(scenes.front()));
  else
    view.setSplitScenes(std::move(scenes[0]), std::move(scenes[1]));
  QApplication::processEvents();
  if (!view.waitUntilBuilt(kWaitForBuild_s)) return Error(png.string() + ": the scene did not finish building");
  // Showing the scene drew its frame; it is written as drawn rather than drawn twice.
  return view.saveScreenshot(png, false);
}

}  // namespace tilam::widgets
