#pragma once
// A pitch/roll chart of terrain profiles (Qt Charts): the attitude of one or more runs against the distance
// along their paths, with the terrain model's prediction (core/pipeline/terrain_profile.h).

#include <filesystem>
#include <memory>
#include <vector>

#include <QColor>
#include <QSize>
#include <QString>
#include <QWidget>

#include "tilam/core/pipeline/terrain_profile.h"
#include "tilam/core/result.h"

namespace tilam::widgets {

/// One run's profile as plotted.
struct ProfileSeries {
  QString name;  ///< legend entry; the prediction's line is "<name> (model)"
  std::vector<TerrainProfileSample> samples;
  /// Draws the measured line dashed (a reference run next to another); its prediction is then dotted.
  bool dashed = false;
  QColor color;  ///< invalid: the series' place in a fixed palette picks one
};

/// Two charts stacked on one distance axis (m): pitch on top, roll below (deg; rotation.h, positive pitch = nose
/// down, positive roll = left side up; the axis titles say "+ down" and "+ left up"). Per series a solid line of the
/// measured attitude and a dashed line, in the same colour, of the model's prediction where the model covered (broken
/// where it did not). One legend, above the pitch chart; both plot areas span the same width so that a distance is at
/// one x in both. GUI thread only.
class ProfileChart : public QWidget {
  Q_OBJECT

 public:
  explicit ProfileChart(QWidget* parent = nullptr);
  ~ProfileChart() override;

  enum class Charts { Both, Pitch, Roll };
  Q_ENUM(Charts)
  /// Shows `profiles` in place of what was shown, in both charts or one; axis ranges fit the data of all of
  /// them. Lines like those shown (a growing live profile) take the new points in place. Supersedes a pending
  /// showProfiles.
  void setProfiles(const std::vector<ProfileSeries>& profiles, Charts which = Charts::Both);
  /// setProfiles spread over the event loop, for a window that must stay responsive: the pitch chart now, the
  /// roll chart 60 ms later (each takes ~20-30 ms to lay out and draw under software rendering; both at once
  /// held the GUI thread ~60 ms). profiles() is `profiles` at once.
  void showProfiles(const std::vector<ProfileSeries>& profiles);
  /// True while the roll chart of a showProfiles waits for its turn.
  bool updating() const;
  const std::vector<ProfileSeries>& profiles() const;

  /// Renders the chart at `size` (pixels; independent of the widget's own size, which is left alone) and writes it
  /// as PNG atomically (temp file, then rename). The error names the path. Throws std::invalid_argument for an
  /// empty size.
  [[nodiscard]] Status saveImage(const std::filesystem::path& png, QSize size) const;

 signals:
  /// The charts `which` now show profiles(): at the end of each setProfiles, and so when the roll chart of a
  /// showProfiles has been drawn (a superseded one is not).
  void drawn(tilam::widgets::ProfileChart::Charts which);

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  void alignPlotAreas();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tilam::widgets
