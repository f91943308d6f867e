#pragma once
// Third-party point clouds: readers for PCD, PLY, KITTI .bin, 3DTK uos .3d/.pose and CSV/XYZ text, and
// writers for PCD, PLY and XYZ/CSV (for `tilam merge --aligned OUT` and map export).
//
// All readers are strict parsers over the whole file content: every size and count is checked before it is
// used, and a bad file gives an Error naming the file and the line (text) or byte offset (binary) and what
// was expected there. Nothing is printed; PCL's file readers are not used (PCD goes through our own codec
// of pcd.h, PLY through our own vertex reader, checked against PCL's reader and writer in tests/io).
//
// Non-finite points. Organised third-party clouds mark missing returns with NaN coordinates. A point is
// non-finite when x, y, z or its intensity is NaN or infinite. With CloudReadOptions::skip_non_finite (the
// default) such points are dropped and counted in LoadedCloud::num_skipped_non_finite; without it the first
// one is an Error naming its point index and line or byte offset. Session scans (pcd.h) never allow them.
//
// Frames and units. Points are returned in metres, in the frame of the file, except for 3DTK uos files,
// which are converted from 3DTK's left-handed centimetre frame to TILAM's right-handed metre frame (see
// pointFromUos). KITTI points are in the Velodyne frame (x forward, y left, z up).
//
// All functions are thread-safe (no shared state).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"

namespace tilam {

/// File formats of point clouds.
enum class CloudFormat {
  Pcd,       ///< PCL's PCD v0.7: ascii, binary, binary_compressed
  Ply,       ///< PLY: ascii, binary_little_endian, binary_big_endian; the "vertex" element
  KittiBin,  ///< KITTI Velodyne scan: little-endian float32 x y z reflectance, 16 bytes per point
  Uos3d,     ///< 3DTK "uos" scan: ASCII "x y z" per line, centimetres, 3DTK's left-handed frame
  Csv,       ///< comma- or whitespace-separated text (.csv, .xyz, .txt), with or without a header line
};

/// The format of a file from its extension (case-insensitive): .pcd, .ply, .bin (KITTI), .3d (uos),
/// .csv/.xyz/.txt (text); nullopt for any other extension.
std::optional<CloudFormat> cloudFormatFromPath(const std::filesystem::path& path);

/// A short lower-case name of the format: "pcd", "ply", "kitti_bin", "uos_3d", "csv".
std::string_view toString(CloudFormat format);

/// The format named `name` as toString writes it; nullopt for any other text.
std::optional<CloudFormat> cloudFormatFromString(std::string_view name);

/// Options of readPointCloud.
struct CloudReadOptions {
  /// Read the file as this format whatever its extension; default: from the extension.
  std::optional<CloudFormat> format;
  /// Drop non-finite points (counted in LoadedCloud::num_skipped_non_finite); false: they are an Error.
  bool skip_non_finite = true;
  /// uos only: keep a point only when uos_min_range_cm < |p| < uos_max_range_cm (3DTK's range filter,
  /// src/slam6d/pointfilter.cc: strict comparisons of the squared range, in the file's centimetres).
  bool uos_range_filter = true;
  /// Returns at or below this range are invalid near returns (3DTK dat/config.ini: min=48).
  double uos_min_range_cm = 48.0;
  /// Returns at or beyond this range are "no return" saturations. 3DTK's dat/config.ini says max=3276, but
  /// the saturated returns of the 3DTK example scans lie at 3275.8-3276.7 cm (the coordinates are rounded),
  /// so 3276 would keep 76 of them in scan000; 3275 drops them all (the next range below is 3238 cm).
  double uos_max_range_cm = 3275.0;

  /// Ok, or an Error naming the first bad field (ranges must be finite, min >= 0 and min < max).
  [[nodiscard]] Status validate() const;
};

/// A cloud read from a file, with what the reader did to it.
struct LoadedCloud {
  /// Points in metres; intensity when the file has one (PCD `intensity`, PLY `intensity` or
  /// `scalar_intensity`, KITTI reflectance, a text column named intensity); label from an integer PCD field
  /// `true_ground` (preferred) or `ground`: 1 Ground, 0 NonGround, 255 or -1 Unknown; line from an integer
  /// PCD field `line`.
  PointCloud cloud;
  CloudFormat format = CloudFormat::Pcd;
  std::size_t num_records = 0;             ///< points (records, data lines) in the file
  std::size_t num_skipped_non_finite = 0;  ///< dropped because skip_non_finite is set
  std::size_t num_skipped_range = 0;       ///< dropped by the uos range filter
  std::string frame_note;                  ///< the frame and unit conversion applied, for reports
};

/// Reads the point cloud in `path` (format from the extension or options.format). Errors: unknown
/// extension, unreadable file, bad content (naming file and line or byte), a non-finite point when
/// skip_non_finite is false, and "<file>: no points" when no point is left.
Result<LoadedCloud> readPointCloud(const std::filesystem::path& path, const CloudReadOptions& options = {});

/// readPointCloud over a file's whole content; `source` names the file in messages.
Result<LoadedCloud> parsePointCloud(std::string_view bytes, std::string_view source, CloudFormat format,
                                    const CloudReadOptions& options = {});

// ---------------------------------------------------------------------------------------------------------
// 3DTK uos

/// A point of a 3DTK uos file (centimetres; 3DTK's left-handed frame x right, y up, z forward) in TILAM's
/// right-handed frame (metres; x forward, y left, z up):
///
///     p_ours = A p_3dtk / 100,  A = [0 0 1; -1 0 0; 0 1 0],  i.e. x = z_3dtk, y = -x_3dtk, z = y_3dtk.
///
/// A maps the 3DTK coordinates of the physical directions forward, left, up to (1,0,0), (0,1,0), (0,0,1).
/// det A = -1: A is orthogonal but not a rotation, and it cannot be one -- it converts coordinates between
/// a left-handed and a right-handed basis of the same space, which reverses orientation. (A rotation, det
/// +1, would mirror the scene.) Conjugating by A keeps rotations proper: see uosPoseToOurs.
Eigen::Vector3d pointFromUos(const Eigen::Vector3d& p_3dtk_cm);

/// The matrix A of pointFromUos.
Eigen::Matrix3d uosAxesToOurs();

/// The pose of a 3DTK .pose file -- position (cm) and angles theta_x theta_y theta_z (degrees) in 3DTK's
/// frame -- as T_world_scan in TILAM's frame (metres): p_world = T * p_scan, both in our frame.
///
/// 3DTK (include/slam6d/globals.icc EulerToMatrix4, applied by transform3 as p' = M p + t; BasicScan turns
/// the .pose into its transMatOrg this way, src/slam6d/basicScan.cc; readPoseHelper in src/scanio/helper.cc
/// reads the 6 numbers and converts degrees to radians) uses, in its own coordinates,
///
///     M = Rx(theta_x) Ry(theta_y) Rz(theta_z),  t = rPos,
///
/// with the textbook right-handed matrices Rx, Ry, Rz. In our frame p_ours = A p / 100, so
///
///     R_ours = A M A^T,  t_ours = A t / 100.
///
/// For A = -Q with Q a rotation, A R(n, a) A^T = R(A n, -a), hence about our axes A Rx(a) A^T = Ry(a),
/// A Ry(b) A^T = Rz(-b), A Rz(c) A^T = Rx(-c), and
///
///     R_ours = Ry(theta_x) Rz(-theta_y) Rx(-theta_z):
///
/// 3DTK's theta_x turns about its right axis (our y, taken positive: nose down), theta_y about its up axis
/// (positive turns forward to the right: our yaw is -theta_y), theta_z about its forward axis (our roll is
/// -theta_z). The product is not in our Z-Y-X order (rotation.h), so the angles are not our Euler angles
/// except when only one of them is non-zero.
Eigen::Isometry3d uosPoseToOurs(const Eigen::Vector3d& position_3dtk_cm, const Eigen::Vector3d& theta_3dtk_deg);

/// Parses a 3DTK .pose file ("x y z" in cm, then "theta_x theta_y theta_z" in degrees; 3DTK reads 6
/// whitespace-separated numbers, so any line layout is accepted) and returns uosPoseToOurs of it. Errors
/// name the line of a bad or non-finite number, or the count when there are not exactly 6 numbers.
Result<Eigen::Isometry3d> parseUosPose(std::string_view bytes, std::string_view source);

/// readWholeFile + parseUosPose.
Result<Eigen::Isometry3d> readUosPose(const std::filesystem::path& path);

// ---------------------------------------------------------------------------------------------------------
// Writers

/// Largest |coordinate| (m) written as a 32-bit float. Below 2^14 m a float's spacing is at most 2^-10 m, so
/// rounding moves a coordinate by at most 0.49 mm -- far below the centimetre noise of a laser return. A
/// cloud with any coordinate beyond it (georeferenced maps) is written with 64-bit doubles.
inline constexpr double kMaxFloatCoordinate_m = 1e4;

/// Field separator of written text clouds.
enum class TextSeparator { Space, Comma };

/// Which PCD field the writers store PointCloud::label in. Both read back as labels (readPointCloud).
enum class LabelField {
  TrueGround,  ///< "true_ground": the truth (session scans, the simulator)
  Ground,      ///< "ground": a classification, e.g. the output of `tilam ground`
};

/// Options of encodePointCloud and writePointCloud.
struct CloudWriteOptions {
  LabelField label_field = LabelField::TrueGround;  ///< PCD only: the U1 field of the labels
};

/// The file content of `cloud` in `format`:
/// - Pcd: binary PCD as pcd.h describes (x y z, intensity, line, labels as options.label_field: 1 Ground,
///   0 NonGround, 255 Unknown), x y z F4, or F8 when a coordinate exceeds kMaxFloatCoordinate_m.
/// - Ply: binary_little_endian PLY, element vertex with x y z (float, or double as for PCD) and float
///   intensity when the cloud has intensities; lines and labels are not written.
/// - Csv: one point per line, "x y z" or "x y z intensity", numbers in shortest round-trip form (exact),
///   separated by `separator`; a header line "x y z intensity" (Comma: always, "x,y,z[,intensity]") names the
///   columns so that the intensity reads back. Lines and labels are not written.
/// Errors: the cloud fails PointCloud::validate() or has a non-finite intensity (naming the point), or the
/// format is KittiBin or Uos3d (no writer).
Result<std::string> encodePointCloud(const PointCloud& cloud, CloudFormat format,
                                     TextSeparator separator = TextSeparator::Space,
                                     const CloudWriteOptions& options = {});

/// encodePointCloud written atomically (atomic_file.h) to `path`, the format from its extension: .pcd, .ply,
/// .xyz/.txt (Space), .csv (Comma). Other extensions are an Error.
[[nodiscard]] Status writePointCloud(const std::filesystem::path& path, const PointCloud& cloud,
                                     const CloudWriteOptions& options = {});

}  // namespace tilam
