// session.json <-> SessionManifest: the one place where the manifest's JSON mapping lives (layout in
// session_store.h).

#include <string>

#include <nlohmann/json.hpp>

#include "json_document.h"
#include "tilam/core/format.h"
#include "tilam/io/session_store.h"

namespace tilam {
namespace {

using io_detail::JsonDocument;
using io_detail::ObjectReader;
using nlohmann::json;
using nlohmann::ordered_json;

constexpr const char* kFormatName = "tilam-session";
constexpr const char* kEulerConvention = "ZYX yaw-pitch-roll, R_W_B = Rz(yaw) Ry(pitch) Rx(roll)";
constexpr const char* kPitchConvention = "positive nose down";
constexpr const char* kFramesConvention =
    "W world: x east, y north, z up, origin at the start; B base: midpoint of the rear axle, x forward, "
    "z normal to the robot plane; L laser: mirror centre; T_A_B maps B coordinates into A, written as a "
    "4x4 row-major matrix";

const std::pair<const char*, std::string_view> kLogs[] = {{"imu", kImuLogFileName},
                                                          {"odometry", kOdometryLogFileName},
                                                          {"ground_truth", kGroundTruthFileName},
                                                          {"markers", kMarkersFileName}};

// The has_* flag of the log called `key` in kLogs.
template <class Manifest>
auto& logFlag(Manifest& m, std::string_view key) {
  if (key == "imu") return m.has_imu;
  if (key == "odometry") return m.has_odometry;
  if (key == "ground_truth") return m.has_ground_truth;
  return m.has_markers;
}

// ---------------------------------------------------------------------------------------------------------
// Writing

// Rows of numbers and scan records on one line each.
constexpr io_detail::JsonLayout kManifestLayout{120, false, false};

ordered_json toJson(const SessionManifest& m) {
  ordered_json j;
  j["format"] = kFormatName;
  j["format_version"] = m.format_version;
  j["name"] = m.name;
  j["units"] = ordered_json{{"length", "m"}, {"angle", "rad"}, {"time", "s"}};
  j["conventions"] =
      ordered_json{{"euler", kEulerConvention}, {"pitch", kPitchConvention}, {"frames", kFramesConvention}};
  j["source"] =
      ordered_json{{"generator", m.source.generator}, {"scenario", m.source.scenario}, {"seed", m.source.seed}};
  if (m.source.conditions)
    j["source"]["conditions"] =
        ordered_json{{"relief", m.source.conditions->relief}, {"slip_model", m.source.conditions->slip_model}};

  ordered_json T = ordered_json::array();
  for (int r = 0; r < 4; ++r) {
    ordered_json row = ordered_json::array();
    for (int c = 0; c < 4; ++c) row.push_back(m.robot.T_B_L.matrix()(r, c));
    T.push_back(row);
  }
  j["robot"] = ordered_json{{"footprint_length_m", m.robot.footprint_length_m},
                            {"footprint_width_m", m.robot.footprint_width_m},
                            {"T_B_L", T}};

  const LaserSensor& l = m.laser;
  j["laser"] = ordered_json{{"model", l.model},
                            {"convention", std::string(toString(l.convention))},
                            {"range_min_m", l.range_min_m},
                            {"range_max_m", l.range_max_m},
                            {"range_resolution_m", l.range_resolution_m},
                            {"range_noise_m", l.range_noise_m},
                            {"beam_min_deg", l.beam_min_deg},
                            {"beam_max_deg", l.beam_max_deg},
                            {"beam_step_deg", l.beam_step_deg},
                            {"turntable_min_deg", l.turntable_min_deg},
                            {"turntable_max_deg", l.turntable_max_deg},
                            {"turntable_step_deg", l.turntable_step_deg},
                            {"line_rate_hz", l.line_rate_hz}};
  j["imu"] = ordered_json{{"model", m.imu.model},
                          {"rate_hz", m.imu.rate_hz},
                          {"attitude_noise_rad", m.imu.attitude_noise_rad},
                          {"rate_noise_rad_s", m.imu.rate_noise_rad_s},
                          {"rate_bias_rad_s", m.imu.rate_bias_rad_s}};
  j["odometry"] = ordered_json{{"model", m.odometry.model},
                               {"rate_hz", m.odometry.rate_hz},
                               {"speed_noise_m_s", m.odometry.speed_noise_m_s},
                               {"slip_fraction", m.odometry.slip_fraction}};
  j["nominal_speed_m_s"] = m.nominal_speed_m_s;
  ordered_json path = ordered_json::array();
  for (const Eigen::Vector2d& p : m.planned_path_W) path.push_back(ordered_json::array({p.x(), p.y()}));
  j["planned_path_W"] = path;
  ordered_json logs = ordered_json::object();
  for (const auto& [key, file] : kLogs)
    if (logFlag(m, key)) logs[key] = std::string(file);
  j["logs"] = logs;
  ordered_json scans = ordered_json::array();
  for (const ScanRecord& s : m.scans)
    scans.push_back(ordered_json{{"index", s.index},
                                 {"time_s", s.t_s},
                                 {"duration_s", s.duration_s},
                                 {"file", s.file},
                                 {"points", s.num_points}});
  j["scans"] = scans;
  return j;
}

// ---------------------------------------------------------------------------------------------------------
// Reading

// Reads an array of `rows` x `cols` numbers (cols > 0; rows == 0: any number of rows).
Status readMatrix(const JsonDocument& doc, const json& value, const std::string& path, std::size_t rows,
                  std::size_t cols, std::vector<double>& out) {
  TILAM_RETURN_IF_ERROR(doc.expectArray(value, path, rows));
  out.clear();
  for (std::size_t r = 0; r < value.size(); ++r) {
    const std::string row_path = JsonDocument::element(path, r);
    TILAM_RETURN_IF_ERROR(doc.expectArray(value[r], row_path, cols));
    for (std::size_t c = 0; c < cols; ++c) {
      double v = 0.0;
      TILAM_RETURN_IF_ERROR(doc.number(value[r][c], JsonDocument::element(row_path, c), v));
      out.push_back(v);
    }
  }
  return Status::ok();
}

Status readManifest(const JsonDocument& doc, SessionManifest& m) {
  const json& root = doc.root();
  TILAM_RETURN_IF_ERROR(doc.expectObject(root, ""));
  const ObjectReader top(doc, root, "");

  // Format and version first: a manifest of another version may have any other keys.
  if (!root.contains("format"))
    return Error(doc.at("") + "missing key 'format' (expected \"" + kFormatName + "\"): not a TILAM session manifest");
  TILAM_RETURN_IF_ERROR(top.exactString("format", kFormatName));
  if (!root.contains("format_version"))
    return Error(doc.at("") + "missing key 'format_version'; this build reads " + kFormatName + " version " +
                 std::to_string(kSessionFormatVersion));
  std::int64_t version = 0;
  TILAM_RETURN_IF_ERROR(top.integer("format_version", 0, 1000000, version));
  if (version != kSessionFormatVersion)
    return Error(doc.at("format_version") + "format_version is " + std::to_string(version) + "; this build reads " +
                 kFormatName + " version " + std::to_string(kSessionFormatVersion) + " only");
  m.format_version = static_cast<int>(version);

  TILAM_RETURN_IF_ERROR(
      top.onlyKeys({"format", "format_version", "name", "units", "conventions", "source", "robot", "laser", "imu",
                    "odometry", "nominal_speed_m_s", "planned_path_W", "logs", "scans"}));
  TILAM_RETURN_IF_ERROR(top.string("name", m.name));

  auto units = top.object("units");
  if (!units) return units.error();
  TILAM_RETURN_IF_ERROR(units->onlyKeys({"length", "angle", "time"}));
  TILAM_RETURN_IF_ERROR(units->exactString("length", "m"));
  TILAM_RETURN_IF_ERROR(units->exactString("angle", "rad"));
  TILAM_RETURN_IF_ERROR(units->exactString("time", "s"));

  auto conventions = top.object("conventions");
  if (!conventions) return conventions.error();
  TILAM_RETURN_IF_ERROR(conventions->exactString("euler", kEulerConvention));
  TILAM_RETURN_IF_ERROR(conventions->exactString("pitch", kPitchConvention));
  std::string frames;
  if (conventions->member("frames")) TILAM_RETURN_IF_ERROR(conventions->string("frames", frames));

  auto source = top.object("source");
  if (!source) return source.error();
  TILAM_RETURN_IF_ERROR(source->onlyKeys({"generator", "scenario", "seed", "conditions"}));
  TILAM_RETURN_IF_ERROR(source->string("generator", m.source.generator));
  TILAM_RETURN_IF_ERROR(source->string("scenario", m.source.scenario));
  TILAM_RETURN_IF_ERROR(source->unsignedInteger("seed", m.source.seed));
  if (source->member("conditions")) {
    auto conditions = source->object("conditions");
    if (!conditions) return conditions.error();
    TILAM_RETURN_IF_ERROR(conditions->onlyKeys({"relief", "slip_model"}));
    SimulatedConditions c;
    TILAM_RETURN_IF_ERROR(conditions->number("relief", c.relief));
    TILAM_RETURN_IF_ERROR(conditions->string("slip_model", c.slip_model));
    m.source.conditions = c;
  }

  auto robot = top.object("robot");
  if (!robot) return robot.error();
  TILAM_RETURN_IF_ERROR(robot->onlyKeys({"footprint_length_m", "footprint_width_m", "T_B_L"}));
  TILAM_RETURN_IF_ERROR(robot->number("footprint_length_m", m.robot.footprint_length_m));
  TILAM_RETURN_IF_ERROR(robot->number("footprint_width_m", m.robot.footprint_width_m));
  auto T = robot->member("T_B_L");
  if (!T) return T.error();
  std::vector<double> t;
  TILAM_RETURN_IF_ERROR(readMatrix(doc, **T, robot->childPath("T_B_L"), 4, 4, t));
  if (t[12] != 0.0 || t[13] != 0.0 || t[14] != 0.0 || t[15] != 1.0)
    return Error(doc.at(robot->childPath("T_B_L") + "[3]") + robot->childPath("T_B_L") +
                 "[3]: the last row of a homogeneous transform must be [0, 0, 0, 1]");
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.robot.T_B_L.matrix()(r, c) = t[static_cast<std::size_t>(4 * r + c)];

  auto laser = top.object("laser");
  if (!laser) return laser.error();
  LaserSensor& l = m.laser;
  TILAM_RETURN_IF_ERROR(
      laser->onlyKeys({"model", "convention", "range_min_m", "range_max_m", "range_resolution_m", "range_noise_m",
                       "beam_min_deg", "beam_max_deg", "beam_step_deg", "turntable_min_deg", "turntable_max_deg",
                       "turntable_step_deg", "line_rate_hz"}));
  TILAM_RETURN_IF_ERROR(laser->string("model", l.model));
  std::string convention;
  TILAM_RETURN_IF_ERROR(laser->string("convention", convention));
  auto parsed = scanAngleConventionFromString(convention);
  if (!parsed)
    return Error(doc.at(laser->childPath("convention")) + laser->childPath("convention") + ": " + parsed.message());
  l.convention = *parsed;
  TILAM_RETURN_IF_ERROR(laser->number("range_min_m", l.range_min_m));
  TILAM_RETURN_IF_ERROR(laser->number("range_max_m", l.range_max_m));
  TILAM_RETURN_IF_ERROR(laser->number("range_resolution_m", l.range_resolution_m));
  TILAM_RETURN_IF_ERROR(laser->number("range_noise_m", l.range_noise_m));
  TILAM_RETURN_IF_ERROR(laser->number("beam_min_deg", l.beam_min_deg));
  TILAM_RETURN_IF_ERROR(laser->number("beam_max_deg", l.beam_max_deg));
  TILAM_RETURN_IF_ERROR(laser->number("beam_step_deg", l.beam_step_deg));
  TILAM_RETURN_IF_ERROR(laser->number("turntable_min_deg", l.turntable_min_deg));
  TILAM_RETURN_IF_ERROR(laser->number("turntable_max_deg", l.turntable_max_deg));
  TILAM_RETURN_IF_ERROR(laser->number("turntable_step_deg", l.turntable_step_deg));
  TILAM_RETURN_IF_ERROR(laser->number("line_rate_hz", l.line_rate_hz));

  auto imu = top.object("imu");
  if (!imu) return imu.error();
  TILAM_RETURN_IF_ERROR(
      imu->onlyKeys({"model", "rate_hz", "attitude_noise_rad", "rate_noise_rad_s", "rate_bias_rad_s"}));
  TILAM_RETURN_IF_ERROR(imu->string("model", m.imu.model));
  TILAM_RETURN_IF_ERROR(imu->number("rate_hz", m.imu.rate_hz));
  TILAM_RETURN_IF_ERROR(imu->number("attitude_noise_rad", m.imu.attitude_noise_rad));
  TILAM_RETURN_IF_ERROR(imu->number("rate_noise_rad_s", m.imu.rate_noise_rad_s));
  TILAM_RETURN_IF_ERROR(imu->number("rate_bias_rad_s", m.imu.rate_bias_rad_s));

  auto odometry = top.object("odometry");
  if (!odometry) return odometry.error();
  TILAM_RETURN_IF_ERROR(odometry->onlyKeys({"model", "rate_hz", "speed_noise_m_s", "slip_fraction"}));
  TILAM_RETURN_IF_ERROR(odometry->string("model", m.odometry.model));
  TILAM_RETURN_IF_ERROR(odometry->number("rate_hz", m.odometry.rate_hz));
  TILAM_RETURN_IF_ERROR(odometry->number("speed_noise_m_s", m.odometry.speed_noise_m_s));
  TILAM_RETURN_IF_ERROR(odometry->number("slip_fraction", m.odometry.slip_fraction));

  TILAM_RETURN_IF_ERROR(top.number("nominal_speed_m_s", m.nominal_speed_m_s));

  auto path = top.member("planned_path_W");
  if (!path) return path.error();
  std::vector<double> xy;
  TILAM_RETURN_IF_ERROR(readMatrix(doc, **path, "planned_path_W", 0, 2, xy));
  m.planned_path_W.clear();
  for (std::size_t i = 0; i + 1 < xy.size(); i += 2) m.planned_path_W.emplace_back(xy[i], xy[i + 1]);

  auto logs = top.object("logs");
  if (!logs) return logs.error();
  TILAM_RETURN_IF_ERROR(logs->onlyKeys({"imu", "odometry", "ground_truth", "markers"}));
  for (const auto& [key, file] : kLogs) {
    bool& flag = logFlag(m, key);
    flag = static_cast<bool>(logs->member(key));
    if (flag) TILAM_RETURN_IF_ERROR(logs->exactString(key, std::string(file).c_str()));
  }

  auto scans = top.member("scans");
  if (!scans) return scans.error();
  TILAM_RETURN_IF_ERROR(doc.expectArray(**scans, "scans"));
  m.scans.clear();
  for (std::size_t i = 0; i < (*scans)->size(); ++i) {
    const std::string scan_path = JsonDocument::element("scans", i);
    const json& value = (**scans)[i];
    TILAM_RETURN_IF_ERROR(doc.expectObject(value, scan_path));
    const ObjectReader scan(doc, value, scan_path);
    TILAM_RETURN_IF_ERROR(scan.onlyKeys({"index", "time_s", "duration_s", "file", "points"}));
    ScanRecord record;
    std::int64_t index = 0;
    std::uint64_t points = 0;
    TILAM_RETURN_IF_ERROR(scan.integer("index", 0, 1000000000, index));
    TILAM_RETURN_IF_ERROR(scan.number("time_s", record.t_s));
    TILAM_RETURN_IF_ERROR(scan.number("duration_s", record.duration_s));
    TILAM_RETURN_IF_ERROR(scan.string("file", record.file));
    TILAM_RETURN_IF_ERROR(scan.unsignedInteger("points", points));
    record.index = static_cast<int>(index);
    record.num_points = static_cast<std::size_t>(points);
    m.scans.push_back(record);
  }
  return Status::ok();
}

}  // namespace

std::string sessionScanFileName(std::size_t index) {
  return "scans/" + formatZeroPadded(static_cast<std::int64_t>(index), 3) + ".pcd";
}

Result<SessionManifest> parseSessionManifest(std::string_view json_text, std::string_view source) {
  auto doc = JsonDocument::parse(json_text, source);
  if (!doc) return doc.error();
  SessionManifest manifest;
  TILAM_RETURN_IF_ERROR(readManifest(*doc, manifest));
  if (auto s = manifest.validate(); !s) return s.error().withContext(std::string(source));
  return manifest;
}

Result<std::string> formatSessionManifest(const SessionManifest& manifest) {
  TILAM_RETURN_IF_ERROR(manifest.validate());
  return io_detail::formatJson(toJson(manifest), kManifestLayout);
}

}  // namespace tilam
