#include "tilam/widgets/cloud_view.h"

#include <QVTKOpenGLNativeWidget.h>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>
#include <QVBoxLayout>

#include <algorithm>
#include <array>
#include <system_error>

namespace tilam::widgets {
namespace {

using Rgb = std::array<unsigned char, 3>;

Rgb labelColor(PointLabel label) {
  switch (label) {
    case PointLabel::Ground:
      return {60, 200, 75};
    case PointLabel::NonGround:
      return {225, 50, 45};
    case PointLabel::Unknown:
      break;
  }
  return {170, 170, 170};
}

// A blue-to-yellow ramp (viridis end points, linear in between) for t in [0, 1].
Rgb rampColor(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const Rgb lo{68, 1, 84}, mid{33, 145, 140}, hi{253, 231, 37};
  const auto mix = [](const Rgb& a, const Rgb& b, double s) {
    Rgb c;
    for (int i = 0; i < 3; ++i) c[i] = static_cast<unsigned char>(a[i] + s * (b[i] - a[i]));
    return c;
  };
  return t < 0.5 ? mix(lo, mid, 2.0 * t) : mix(mid, hi, 2.0 * t - 1.0);
}

}  // namespace

struct CloudView::Impl {
  QVTKOpenGLNativeWidget* widget = nullptr;
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkPolyData> poly;
  vtkNew<vtkPolyDataMapper> mapper;
  vtkNew<vtkActor> actor;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
};

CloudView::CloudView(QWidget* parent) : QWidget(parent), impl_(std::make_unique<Impl>()) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  impl_->widget = new QVTKOpenGLNativeWidget(this);
  layout->addWidget(impl_->widget);
  impl_->window->SetMultiSamples(0);  // deterministic pixels for golden-image tests
  impl_->widget->setRenderWindow(impl_->window);
  impl_->window->AddRenderer(impl_->renderer);
  impl_->renderer->GradientBackgroundOn();
  impl_->renderer->SetBackground(0.09, 0.10, 0.13);
  impl_->renderer->SetBackground2(0.22, 0.25, 0.31);
  impl_->mapper->SetInputData(impl_->poly);
  impl_->actor->SetMapper(impl_->mapper);
  impl_->actor->GetProperty()->SetPointSize(2.0f);
  impl_->renderer->AddActor(impl_->actor);
}

CloudView::~CloudView() = default;

void CloudView::setCloud(const PointCloud& cloud, ColorMode mode) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) centroid += p;
  if (!cloud.empty()) centroid /= static_cast<double>(cloud.size());
  impl_->shift = centroid;

  double z_min = 0.0, z_max = 1.0;
  if (!cloud.empty()) {
    const auto [lo, hi] = std::minmax_element(cloud.points.begin(), cloud.points.end(),
                                              [](const auto& a, const auto& b) { return a.z() < b.z(); });
    z_min = lo->z();
    z_max = std::max(hi->z(), z_min + 1e-6);
  }

  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(static_cast<vtkIdType>(cloud.size()));
  vtkNew<vtkUnsignedCharArray> colors;
  colors->SetName("colors");
  colors->SetNumberOfComponents(3);
  colors->SetNumberOfTuples(static_cast<vtkIdType>(cloud.size()));
  vtkNew<vtkCellArray> verts;
  verts->AllocateExact(1, static_cast<vtkIdType>(cloud.size()));
  verts->InsertNextCell(static_cast<vtkIdType>(cloud.size()));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.points[i] - centroid;
    const auto id = static_cast<vtkIdType>(i);
    points->SetPoint(id, p.x(), p.y(), p.z());
    const Rgb c = mode == ColorMode::Label && cloud.hasLabel()
                      ? labelColor(cloud.label[i])
                      : rampColor((cloud.points[i].z() - z_min) / (z_max - z_min));
    colors->SetTypedTuple(id, c.data());
    verts->InsertCellPoint(id);
  }
  impl_->poly->SetPoints(points);
  impl_->poly->SetVerts(verts);
  impl_->poly->GetPointData()->SetScalars(colors);
  impl_->poly->Modified();
  resetCamera();
}

void CloudView::resetCamera() {
  vtkCamera* camera = impl_->renderer->GetActiveCamera();
  camera->SetFocalPoint(0.0, 0.0, 0.0);
  camera->SetPosition(-1.0, -1.6, 1.2);
  camera->SetViewUp(0.0, 0.0, 1.0);
  impl_->renderer->ResetCamera();
  camera->Zoom(1.3);
  impl_->window->Render();
}

Status CloudView::saveScreenshot(const std::filesystem::path& png) {
  std::error_code ec;
  const std::filesystem::path parent = png.parent_path().empty() ? "." : png.parent_path();
  if (!std::filesystem::is_directory(parent, ec))
    return Error(png.string() + ": cannot write the screenshot: directory " + parent.string() + " does not exist");
  impl_->window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(impl_->window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  const std::filesystem::path temp = png.string() + ".tmp";
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(temp.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  if (writer->GetErrorCode() != 0 || !std::filesystem::exists(temp, ec)) {
    std::filesystem::remove(temp, ec);
    return Error(png.string() + ": cannot write the screenshot");
  }
  std::filesystem::rename(temp, png, ec);
  if (ec) {
    std::filesystem::remove(temp, ec);
    return Error(png.string() + ": cannot write the screenshot: " + ec.message());
  }
  return Status::ok();
}

}  // namespace tilam::widgets
