// Value checks of the final, latched state of a finished tilam-robot --sim run, as the npm client recorded it (conformance.mjs --out),
// against the batch run of `tilam process` on the session the robot recorded (the oracle: the same pipeline over
// the same measurements, read back from disk).
//
//   node robot_checks.mjs RESULT.json SESSION_DIR [METHOD]
//
// Exit 0 when every check holds; 1 with every problem listed.

import fs from "node:fs";
import path from "node:path";
import { expectNoProblems, loadResult, pointCloudPoints, quaternionAngleRad, sceneUpdateSummary, topicProblems } from "./check.mjs";

const [resultPath, sessionDir, method = "tilam"] = process.argv.slice(2);
if (!resultPath || !sessionDir) {
  console.error("usage: node robot_checks.mjs RESULT.json SESSION_DIR [METHOD]");
  process.exit(1);
}

// The TUM trajectory: t tx ty tz qx qy qz qw per line.
function readTum(file) {
  return fs
    .readFileSync(file, "utf8")
    .split("\n")
    .filter((l) => l.trim() !== "" && !l.startsWith("#"))
    .map((l) => {
      const v = l.trim().split(/\s+/).map(Number);
      return { t: v[0], position: { x: v[1], y: v[2], z: v[3] }, orientation: { x: v[4], y: v[5], z: v[6], w: v[7] } };
    });
}

// POINTS of a PCD header.
function pcdPoints(file) {
  const header = fs.readFileSync(file).subarray(0, 4096).toString("latin1");
  const m = header.match(/^POINTS (\d+)$/m);
  if (!m) throw new Error(`${file}: no POINTS line in the header`);
  return Number(m[1]);
}

const result = loadResult(resultPath);
const runDir = path.join(sessionDir, "results", method);
const tum = readTum(path.join(runDir, "trajectory.tum"));
const problems = [];
const topics = {
  "/tilam/pose": "foxglove.PoseInFrame",
  "/tilam/trajectory": "foxglove.PosesInFrame",
  "/tilam/scan": "foxglove.PointCloud",
  "/tilam/map": "foxglove.PointCloud",
  "/tilam/terrain": "foxglove.SceneUpdate",
  "/tilam/status": "tilam.Status",
};
for (const [topic, schemaName] of Object.entries(topics)) problems.push(...topicProblems(result, topic, { schemaName }));
if (problems.length === 0) {
  const finalPose = tum[tum.length - 1];
  const closeTo = (pose, where) => {
    const d = Math.hypot(
      pose.position.x - finalPose.position.x,
      pose.position.y - finalPose.position.y,
      pose.position.z - finalPose.position.z,
    );
    if (!(d <= 1e-3)) problems.push(`${where}: ${d} m from the batch run's final pose`);
    const a = quaternionAngleRad(pose.orientation, finalPose.orientation);
    if (!(a <= 1e-4)) problems.push(`${where}: ${a} rad from the batch run's final attitude`);
  };
  const pose = result.topics["/tilam/pose"].last.message;
  if (pose.frame_id !== "world") problems.push(`/tilam/pose: frame_id ${pose.frame_id}, expected world`);
  closeTo(pose.pose, "/tilam/pose");

  const trajectory = result.topics["/tilam/trajectory"].last.message;
  if (trajectory.poses.length !== tum.length)
    problems.push(`/tilam/trajectory: ${trajectory.poses.length} poses, the batch run has ${tum.length}`);
  closeTo(trajectory.poses[trajectory.poses.length - 1], "/tilam/trajectory (last pose)");

  const status = result.topics["/tilam/status"].last.message;
  if (status.state !== "finished") problems.push(`/tilam/status: state ${status.state}, expected finished`);

  const map = result.topics["/tilam/map"].last.message;
  const mapPoints = pointCloudPoints(map);
  const batchPoints = pcdPoints(path.join(runDir, "map.pcd"));
  if (mapPoints.length !== batchPoints)
    problems.push(`/tilam/map: ${mapPoints.length} points, the batch run's map.pcd has ${batchPoints}`);
  if (status.map_points !== mapPoints.length)
    problems.push(`/tilam/status: map_points ${status.map_points}, the map message has ${mapPoints.length}`);
  const grounds = new Set(mapPoints.map((p) => p.ground));
  for (const g of grounds) if (g !== 0 && g !== 1) problems.push(`/tilam/map: ground value ${g} (expected 0 or 1)`);
  if (!grounds.has(0) || !grounds.has(1)) problems.push(`/tilam/map: ground and non-ground expected, found ${[...grounds]}`);

  const scan = pointCloudPoints(result.topics["/tilam/scan"].last.message);
  if (scan.length === 0 || !scan.every((p) => p.ground === 0 || p.ground === 1))
    problems.push(`/tilam/scan: ${scan.length} points, each with ground 0 or 1 expected`);

  const terrain = sceneUpdateSummary(result.topics["/tilam/terrain"].last.message);
  if (terrain.length !== 1 || terrain[0].triangles === 0)
    problems.push(`/tilam/terrain: one entity with triangles expected, found ${JSON.stringify(terrain)}`);
}
try {
  expectNoProblems(problems, `robot run ${resultPath}`);
  console.log(`robot_checks: ${Object.keys(topics).length} topics match the batch run of ${sessionDir}`);
} catch (e) {
  console.error(e.message);
  process.exit(1);
}
