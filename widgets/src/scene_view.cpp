#include "tilam/widgets/scene_view.h"

#include <QVTKOpenGLNativeWidget.h>
#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkIdTypeArray.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkLegendBoxActor.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPointPicker.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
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
#include <QTimer>
#include <QVBoxLayout>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <string_view>

#include "tilam/inspector/cloud_colors.h"
#include "tilam/io/atomic_file.h"

namespace tilam::widgets {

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

constexpr std::size_t kDefaultLodThreshold = 2'000'000;
// Points of the decimated copy drawn while the camera moves and for the first frame of a large cloud: about
// 0.2 s a frame under Mesa's software renderer on this 2-core machine (README, `--bench render`).
constexpr std::size_t kLodPoints = 400'000;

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

// The bounds the camera frames: every polyline, marker and surface vertex, and the 0.5 % .. 99.5 % range of the
// cloud points per axis (a few far, stray returns would otherwise shrink the scene to a dot).
Bounds sceneBounds(const std::vector<Scene>& scenes, bool for_camera = false) {
  Bounds b;
  std::array<std::vector<double>, 3> coords;
  for (const Scene& s : scenes) {
    const bool path_only =
        for_camera && s.frame_path_only && !(s.polylines.empty() && s.markers.empty() && s.surfaces.empty());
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

// The points of `cloud` with index step `stride`, shifted, as one poly-vertex cell, coloured by `colors`.
Ptr<vtkPolyData> cloudPolyData(const PointCloud& cloud, const std::vector<Rgb>& colors, const Eigen::Vector3d& shift,
                               std::size_t stride) {
  const std::size_t n = (cloud.size() + stride - 1) / stride;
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
  for (std::size_t k = 0, i = 0; i < cloud.size(); i += stride, ++k) {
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

struct SceneView::Impl {
  QVTKOpenGLNativeWidget* widget = nullptr;
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  std::vector<Ptr<vtkRenderer>> renderers;
  std::vector<Scene> scenes;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  ColorMode override_mode = ColorMode::Class;
  bool has_override_mode = false;
  float point_size_px = 0.0f;  // 0: each layer's own
  std::size_t lod_threshold = kDefaultLodThreshold;
  bool lod_on = false;
  bool keep_camera = false;  // the next rebuild keeps the camera (updateScene)
  CameraPreset preset = CameraPreset::ThreeQuarter;

  struct LayerActors {
    std::vector<Ptr<vtkActor>> full;  // one per viewport
    std::vector<Ptr<vtkActor>> lod;   // decimated copies (large clouds only)
    bool visible = true;
  };
  std::map<std::string, LayerActors> layers;

  vtkNew<vtkPointPicker> picker;
  bool measure_mode = false;
  std::optional<Eigen::Vector3d> measure_first;
  Ptr<vtkActor> measure_actor;
  int press_x = 0, press_y = 0;
  double build_s = 0.0, first_frame_s = 0.0;
};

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
  const auto observe = [this, interactor](unsigned long event, auto handler) {
    vtkNew<vtkCallbackCommand> command;
    command->SetClientData(this);
    command->SetCallback(handler);
    interactor->AddObserver(event, command);
  };
  observe(vtkCommand::StartInteractionEvent,
          [](vtkObject*, unsigned long, void* self, void*) { static_cast<SceneView*>(self)->setInteractiveLod(true); });
  observe(vtkCommand::EndInteractionEvent, [](vtkObject*, unsigned long, void* self, void*) {
    static_cast<SceneView*>(self)->setInteractiveLod(false);
    static_cast<SceneView*>(self)->impl_->window->Render();
  });
  observe(vtkCommand::LeftButtonPressEvent, [](vtkObject* caller, unsigned long, void* self, void*) {
    auto* view = static_cast<SceneView*>(self);
    const int* pos = static_cast<vtkRenderWindowInteractor*>(caller)->GetEventPosition();
    view->impl_->press_x = pos[0];
    view->impl_->press_y = pos[1];
  });
  observe(vtkCommand::LeftButtonReleaseEvent, [](vtkObject* caller, unsigned long, void* self, void*) {
    auto* view = static_cast<SceneView*>(self);
    const int* pos = static_cast<vtkRenderWindowInteractor*>(caller)->GetEventPosition();
    if (std::abs(pos[0] - view->impl_->press_x) > 2 || std::abs(pos[1] - view->impl_->press_y) > 2) return;
    // The interactor counts from the bottom left in device pixels; pickPoint takes widget pixels.
    const double ratio = view->devicePixelRatioF();
    const int height = view->impl_->window->GetSize()[1];
    view->pickPoint(static_cast<int>(pos[0] / ratio), static_cast<int>((height - 1 - pos[1]) / ratio));
  });
}

SceneView::~SceneView() = default;

void SceneView::setScene(Scene scene) {
  impl_->scenes.clear();
  impl_->scenes.push_back(std::move(scene));
  impl_->preset = impl_->scenes.front().camera;
  rebuild();
}

void SceneView::updateScene(Scene scene) {
  if (impl_->renderers.empty() || impl_->scenes.size() != 1) return setScene(std::move(scene));
  impl_->scenes.front() = std::move(scene);
  impl_->keep_camera = true;
  rebuild();
}

void SceneView::setSplitScenes(Scene left, Scene right) {
  impl_->scenes.clear();
  impl_->scenes.push_back(std::move(left));
  impl_->scenes.push_back(std::move(right));
  impl_->preset = impl_->scenes.front().camera;
  rebuild();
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

const std::vector<Scene>& SceneView::scenes() const { return impl_->scenes; }

void SceneView::setCloudColorMode(ColorMode mode) {
  impl_->override_mode = mode;
  impl_->has_override_mode = true;
  // Keep the camera: recolouring is not a new scene.
  vtkCamera* camera = impl_->renderers.empty() ? nullptr : impl_->renderers.front()->GetActiveCamera();
  vtkNew<vtkCamera> saved;
  if (camera) saved->DeepCopy(camera);
  rebuild();
  if (camera) impl_->renderers.front()->GetActiveCamera()->DeepCopy(saved);
  impl_->window->Render();
}

void SceneView::setPointSize(float size_px) {
  impl_->point_size_px = size_px;
  for (const Scene& scene : impl_->scenes) {
    for (const CloudLayer& layer : scene.clouds) {
      auto it = impl_->layers.find(layer.name);
      if (it == impl_->layers.end()) continue;
      for (auto& actor : it->second.full) actor->GetProperty()->SetPointSize(size_px);
      for (auto& actor : it->second.lod) actor->GetProperty()->SetPointSize(size_px);
    }
  }
  impl_->window->Render();
}

void SceneView::setLayerVisible(const std::string& name, bool visible) {
  auto it = impl_->layers.find(name);
  if (it == impl_->layers.end()) return;
  it->second.visible = visible;
  setInteractiveLod(impl_->lod_on);
  impl_->window->Render();
}

bool SceneView::isLayerVisible(const std::string& name) const {
  auto it = impl_->layers.find(name);
  return it != impl_->layers.end() && it->second.visible;
}

void SceneView::setLodThreshold(std::size_t points) { impl_->lod_threshold = points; }

void SceneView::setInteractiveLod(bool on) {
  impl_->lod_on = on;
  for (auto& [name, layer] : impl_->layers) {
    const bool lod = on && !layer.lod.empty();
    for (auto& actor : layer.full) actor->SetVisibility(layer.visible && !lod);
    for (auto& actor : layer.lod) actor->SetVisibility(layer.visible && lod);
  }
}

void SceneView::setCameraPreset(CameraPreset preset) {
  impl_->preset = preset;
  if (impl_->renderers.empty()) return;
  vtkRenderer* renderer = impl_->renderers.front();
  vtkCamera* camera = renderer->GetActiveCamera();
  const Bounds bounds = sceneBounds(impl_->scenes, true);
  const Eigen::Vector3d center = bounds.center() - impl_->shift;
  const std::vector<Eigen::Vector3d>& path = impl_->scenes.front().path;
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
      renderer->ResetCameraClippingRange();
      impl_->window->Render();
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
  renderer->ResetCameraClippingRange();
  impl_->window->Render();
}

void SceneView::rebuild() {
  const auto build_start = std::chrono::steady_clock::now();
  Impl& d = *impl_;
  // The camera of a kept view, in world coordinates (the shift moves with the scene's bounds).
  struct KeptCamera {
    Eigen::Vector3d position_W, focal_W, up;
    double view_angle_deg = 30.0;
  };
  std::optional<KeptCamera> kept;
  if (d.keep_camera && !d.renderers.empty()) {
    vtkCamera* camera = d.renderers.front()->GetActiveCamera();
    KeptCamera k;
    camera->GetPosition(k.position_W.data());
    camera->GetFocalPoint(k.focal_W.data());
    camera->GetViewUp(k.up.data());
    k.view_angle_deg = camera->GetViewAngle();
    k.position_W += d.shift;
    k.focal_W += d.shift;
    kept = k;
  }
  d.keep_camera = false;
  for (auto& renderer : d.renderers) d.window->RemoveRenderer(renderer);
  d.renderers.clear();
  d.layers.clear();
  d.measure_actor = nullptr;
  d.measure_first.reset();
  const Bounds bounds = sceneBounds(d.scenes);
  // Whole metres: the shift is then exact in every format and readable in a debugger.
  d.shift = bounds.center().array().round().matrix();

  const std::size_t n = d.scenes.size();
  const int* view_size = d.window->GetSize();
  const int view_height = std::max(1, view_size[1]);
  for (std::size_t v = 0; v < n; ++v) {
    const Scene& scene = d.scenes[v];
    auto renderer = Ptr<vtkRenderer>::New();
    renderer->SetViewport(static_cast<double>(v) / n, 0.0, static_cast<double>(v + 1) / n, 1.0);
    renderer->GradientBackgroundOn();
    renderer->SetBackground(0.09, 0.10, 0.13);
    renderer->SetBackground2(0.22, 0.25, 0.31);
    if (v > 0) renderer->SetActiveCamera(d.renderers.front()->GetActiveCamera());
    d.window->AddRenderer(renderer);
    d.renderers.push_back(renderer);

    auto legend = Ptr<vtkLegendBoxActor>::New();
    std::vector<std::pair<std::string, Rgb>> legend_entries;
    Ptr<vtkScalarBarActor> bar;

    for (const CloudLayer& layer : scene.clouds) {
      const ColorMode mode =
          d.has_override_mode && layer.color_mode != ColorMode::Fixed ? d.override_mode : layer.color_mode;
      const CloudColors colors = colorCloud(layer.cloud, mode, layer.color);
      const auto make_actor = [&](std::size_t stride) {
        auto mapper = Ptr<vtkPolyDataMapper>::New();
        mapper->SetInputData(cloudPolyData(layer.cloud, colors.rgb, d.shift, stride));
        auto actor = Ptr<vtkActor>::New();
        actor->SetMapper(mapper);
        actor->GetProperty()->SetPointSize(d.point_size_px > 0.0f ? d.point_size_px : layer.point_size_px);
        actor->GetProperty()->SetOpacity(layer.opacity);
        actor->GetProperty()->LightingOff();
        renderer->AddActor(actor);
        return actor;
      };
      Impl::LayerActors& actors = d.layers[layer.name];
      actors.full.push_back(make_actor(1));
      if (layer.cloud.size() > d.lod_threshold) {
        auto lod = make_actor((layer.cloud.size() + kLodPoints - 1) / kLodPoints);
        lod->SetVisibility(false);
        actors.lod.push_back(lod);
      }
      if (!layer.legend.empty()) {
        if (colors.mode_used == ColorMode::Class) {
          legend_entries.emplace_back(layer.legend + ": ground", palette::kGround);
          legend_entries.emplace_back(layer.legend + ": non-ground", palette::kNonGround);
        } else if (colors.mode_used == ColorMode::ScanIndex) {
          std::vector<std::int32_t> values(layer.cloud.line.begin(), layer.cloud.line.end());
          std::sort(values.begin(), values.end());
          values.erase(std::unique(values.begin(), values.end()), values.end());
          if (values.size() > 10) values.resize(10);
          for (std::int32_t value : values)
            legend_entries.emplace_back(layer.legend + ": scan " + std::to_string(value),
                                        palette::category(std::max(value, 0)));
        } else {
          legend_entries.emplace_back(layer.legend, mode == ColorMode::Fixed ? layer.color : palette::ramp(0.6));
        }
      }
      if (!bar && scene.show_color_bar && colors.ramp) {
        bar = Ptr<vtkScalarBarActor>::New();
        bar->SetLookupTable(rampTable(colors.ramp->lo, colors.ramp->hi, colors.ramp->grey));
        bar->SetTitle(colors.ramp->title.c_str());
      }
    }
    for (const SurfaceLayer& layer : scene.surfaces) {
      auto mapper = Ptr<vtkPolyDataMapper>::New();
      mapper->SetInputData(surfacePolyData(layer, d.shift));
      const auto table = rampTable(layer.value_min, layer.value_max, false);
      mapper->SetLookupTable(table);
      mapper->SetScalarRange(layer.value_min, layer.value_max);
      mapper->SetScalarModeToUsePointData();
      mapper->ScalarVisibilityOn();
      auto actor = Ptr<vtkActor>::New();
      actor->SetMapper(mapper);
      actor->GetProperty()->SetOpacity(layer.opacity);
      actor->GetProperty()->SetAmbient(0.35);
      actor->GetProperty()->SetDiffuse(0.75);
      renderer->AddActor(actor);
      d.layers[layer.name].full.push_back(actor);
      if (!layer.legend.empty()) legend_entries.emplace_back(layer.legend, palette::ramp(0.5));
      if (scene.show_color_bar) {
        bar = Ptr<vtkScalarBarActor>::New();
        bar->SetLookupTable(table);
        bar->SetTitle(layer.value_title.c_str());
      }
    }
    const auto add_lines = [&](const std::string& name, Ptr<vtkPolyData> lines, const Rgb& color, double radius_m) {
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
      renderer->AddActor(actor);
      d.layers[name].full.push_back(actor);
    };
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
    }
  }
  // A large cloud shows its decimated copy first, then the full resolution from the event loop: the first
  // frame comes after a fraction of the full frame's time, and the window stays responsive meanwhile.
  bool any_lod = false;
  for (const auto& entry : d.layers) any_lod = any_lod || !entry.second.lod.empty();
  setInteractiveLod(any_lod);
  d.build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
  const auto render_start = std::chrono::steady_clock::now();
  if (kept && !d.renderers.empty()) {
    vtkCamera* camera = d.renderers.front()->GetActiveCamera();
    const Eigen::Vector3d position = kept->position_W - d.shift, focal = kept->focal_W - d.shift;
    camera->SetPosition(position.data());
    camera->SetFocalPoint(focal.data());
    camera->SetViewUp(kept->up.data());
    camera->SetViewAngle(kept->view_angle_deg);
    for (auto& renderer : d.renderers) renderer->ResetCameraClippingRange();
    d.window->Render();
  } else {
    setCameraPreset(d.preset);
  }
  d.window->WaitForCompletion();
  d.first_frame_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - render_start).count();
  if (any_lod) {
    QTimer::singleShot(0, this, [this] {
      if (impl_->lod_on) {
        setInteractiveLod(false);
        impl_->window->Render();
      }
    });
  }
}

std::optional<Eigen::Vector3d> SceneView::pickPoint(int x, int y) {
  Impl& d = *impl_;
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
  const auto start = std::chrono::steady_clock::now();
  impl_->window->Render();
  impl_->window->WaitForCompletion();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

SceneView::Timings SceneView::lastTimings() const { return {impl_->build_s, impl_->first_frame_s}; }

bool SceneView::showsDecimatedCopy() const { return impl_->lod_on; }

Status SceneView::saveScreenshot(const std::filesystem::path& png) {
  setInteractiveLod(false);  // screenshots are full resolution
  impl_->window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(impl_->window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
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
  if (scenes.empty() || scenes.size() > 2) return Error(png.string() + ": nothing to render");
  SceneView view;
  view.setFixedSize(width, height);
  view.show();
  QApplication::processEvents();
  if (scenes.size() == 1)
    view.setScene(std::move(scenes.front()));
  else
    view.setSplitScenes(std::move(scenes[0]), std::move(scenes[1]));
  QApplication::processEvents();
  return view.saveScreenshot(png);
}

}  // namespace tilam::widgets
