#pragma once
// Scans as PCD files (Point Cloud Data, PCL's format, v0.7).
//
// Written files are binary PCD, one point per measurement, fields in this order:
//   x y z          F4  point in the laser frame L, metres (Scan::cloud_L, or eq. 1-3 of the raw scan when
//                      cloud_L is empty)
//   intensity      F4  when the cloud (or else the raw scan) has intensities
//   range beam turntable  F4  R (m), gamma (rad), phi (rad): when the raw scan has one measurement per point
//   line           I4  scan line index: when the cloud (or else the raw scan) has lines
//   true_ground    U1  when the cloud has labels: 1 Ground, 0 NonGround, 255 Unknown (255 is the byte of
//                      PointLabel::Unknown = -1, so a signed I1 field with -1 reads the same)
// Values are stored as 32-bit floats (what PCL tools expect): doubles are rounded to the nearest float, so
// they read back exactly only when they are floats already. Same Scan, same bytes.
//
// Readers accept ascii, binary and binary_compressed PCD with any field order, extra fields (ignored),
// padding fields "_" (left out of binary_compressed blocks, as PCL writes them), and any numeric type for
// the known fields. The header and all sizes are checked before any data is touched; session scans must not
// contain non-finite values (NaN "no return" points of organized third-party clouds are rejected, naming the
// point; third-party clouds, with NaN points and `ground` labels, are read by cloud_readers.h through the
// same codec). The reader never calls PCL's file reader, so PCL never prints; only PCL's LZF decompressor is
// used, for binary_compressed.
// All functions are thread-safe.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tilam/core/result.h"
#include "tilam/core/scan.h"
#include "tilam/core/session.h"

namespace tilam {

/// One column of a PCD file (FIELDS, SIZE, TYPE and COUNT entries).
struct PcdField {
  std::string name;
  std::uint32_t size = 4;   ///< bytes per element: F 4|8, I/U 1|2|4|8
  char type = 'F';          ///< 'F' float, 'I' signed integer, 'U' unsigned integer
  std::uint32_t count = 1;  ///< elements per point
};

/// How the point data follows the header.
enum class PcdEncoding { Ascii, Binary, BinaryCompressed };

/// A validated PCD header.
struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0;
  std::uint64_t height = 1;
  std::uint64_t points = 0;  ///< always width * height
  PcdEncoding encoding = PcdEncoding::Binary;
  std::size_t data_offset = 0;  ///< byte offset of the data (just after the DATA line)
  std::size_t data_line = 0;    ///< line number of the DATA line (ascii data starts on the next line)

  /// Bytes of one point in binary data: sum of size * count over all fields, padding included.
  std::uint64_t pointSize() const;
  /// The index of the field called `name`, if any.
  std::optional<std::size_t> findField(std::string_view name) const;
};

/// Parses and validates the header of a PCD file given as its whole content. `source` names the file in
/// messages. Checks: known keys only (VERSION FIELDS/COLUMNS SIZE TYPE COUNT WIDTH HEIGHT VIEWPOINT POINTS
/// DATA, '#' comments), required keys present (FIELDS SIZE TYPE WIDTH HEIGHT POINTS DATA), one value per
/// field in SIZE/TYPE/COUNT, supported TYPE/SIZE pairs, POINTS == WIDTH * HEIGHT, and that the data the
/// header announces fits in `bytes` (binary: POINTS * pointSize() bytes after the header; compressed: the
/// size words and the compressed block). E.g. "scans/003.pcd: truncated: binary data needs 1234567 bytes
/// after the header at byte 245, the file has 1000000 bytes".
Result<PcdHeader> parsePcdHeader(std::string_view bytes, std::string_view source);

/// Decodes a whole PCD file (see the file comment for the fields). Needs x, y, z; range, beam, turntable
/// and line fill `raw` (all four, or none of range/beam/turntable); the raw scan gets `convention`.
/// Non-finite x/y/z/intensity/raw values and labels other than 0/1/255 (-1) are errors naming the point
/// index and its line (ascii) or byte offset (binary).
Result<Scan> parseScanPcd(std::string_view bytes, std::string_view source, ScanAngleConvention convention);

/// The binary PCD file of a scan. Errors (naming the point) for a cloud that fails PointCloud::validate(),
/// a raw scan whose size differs from the cloud's, cloud and raw intensities or lines that disagree, and
/// values that do not fit a 32-bit float.
Result<std::string> encodeScanPcd(const Scan& scan);

/// Number of points the PCD of `scan` has: cloud_L.size(), or the raw size when cloud_L is empty.
std::size_t scanPointCount(const Scan& scan);

/// encodeScanPcd, written atomically to `path`.
[[nodiscard]] Status writeScanPcd(const std::filesystem::path& path, const Scan& scan);

/// readWholeFile + parseScanPcd.
Result<Scan> readScanPcd(const std::filesystem::path& path, ScanAngleConvention convention);

}  // namespace tilam
