// Unit tests of check.mjs (node --test check.test.mjs): hand-worked values, no server.
import assert from "node:assert/strict";
import test from "node:test";

import {
  expectNoProblems,
  frameTransformProblems,
  pointCloudPoints,
  poseInFrameProblems,
  quaternionAngleRad,
  sceneUpdateSummary,
  timestampNs,
  topicProblems,
} from "./check.mjs";

const half = Math.SQRT1_2;
const pose = { position: { x: 500000.25, y: 5000000.5, z: 312 }, orientation: { x: 0, y: 0, z: half, w: half } };

test("a quaternion and its negation are the same rotation; 90 degrees about z is pi/2 from identity", () => {
  assert.ok(quaternionAngleRad(pose.orientation, { x: 0, y: 0, z: -half, w: -half }) < 1e-7);
  assert.ok(Math.abs(quaternionAngleRad(pose.orientation, { x: 0, y: 0, z: 0, w: 1 }) - Math.PI / 2) < 1e-12);
});

test("poseInFrameProblems names the frame, the timestamp and the position that differ", () => {
  const decoded = { timestamp: { seconds: 1734400000, nanos: 123456789 }, frame_id: "map", pose };
  assert.deepEqual(poseInFrameProblems(decoded, { frameId: "map", pose, timestampNs: 1734400000123456789n }), []);
  const moved = { ...decoded, frame_id: "odom", pose: { ...pose, position: { ...pose.position, x: 500000.26 } } };
  const problems = poseInFrameProblems(moved, { frameId: "map", pose, timestampNs: 1n });
  assert.equal(problems.length, 3);
  assert.match(problems[0], /frame_id "odom", expected "map"/);
  assert.match(problems[1], /timestamp 1734400000123456789 ns/);
  assert.match(problems[2], /pose.position: off by/);
  assert.deepEqual(poseInFrameProblems(moved, { pose }, { positionTolM: 0.02 }), []);
});

test("frameTransformProblems flags a missing rotation", () => {
  const tf = { parent_frame_id: "map", child_frame_id: "base_link", translation: pose.position, rotation: null };
  const expected = {
    parentFrameId: "map",
    childFrameId: "base_link",
    translation: pose.position,
    rotation: pose.orientation,
  };
  const problems = frameTransformProblems(tf, expected);
  assert.deepEqual(problems, ["rotation: missing"]);
});

// The two-point cloud of tests/foxglove (TwoPointLayoutMatchesHandComputedBytes), as tilam::foxglove encodes
// it: stride 19, origin (2, -1, 3); its points worked out by hand.
test("pointCloudPoints unpacks the C++ encoder's layout and adds the pose origin", () => {
  const cloud = {
    fields: [
      { name: "x", offset: 0, type: "FLOAT32" },
      { name: "y", offset: 4, type: "FLOAT32" },
      { name: "z", offset: 8, type: "FLOAT32" },
      { name: "intensity", offset: 12, type: "FLOAT32" },
      { name: "scan", offset: 16, type: "UINT16" },
      { name: "ground", offset: 18, type: "UINT8" },
    ],
    pose: { position: { x: 2, y: -1, z: 3 }, orientation: { x: 0, y: 0, z: 0, w: 1 } },
    point_stride: 19,
    data: "AAAAvwAAoL8AAAAAAAAgQQMAAQAAAD8AAOA/AACAPwAAf0P///8=",
  };
  assert.deepEqual(pointCloudPoints(cloud), [
    { x: 1.5, y: -2.25, z: 3, intensity: 10, scan: 3, ground: 1 },
    { x: 2.5, y: 0.75, z: 4, intensity: 255, scan: 65535, ground: 255 },
  ]);
  assert.throws(() => pointCloudPoints({ ...cloud, point_stride: 18 }), /not a multiple of point_stride 18/);
});

test("pointCloudPoints applies a rotated pose", () => {
  const cloud = {
    fields: [{ name: "x", offset: 0, type: "FLOAT64" }, { name: "y", offset: 8, type: "FLOAT64" }],
    pose: { position: { x: 0, y: 0, z: 10 }, orientation: { x: 0, y: 0, z: half, w: half } },
    point_stride: 16,
    data: Buffer.from(new Float64Array([1, 2]).buffer).toString("base64"),
  };
  const [p] = pointCloudPoints(cloud);
  assert.ok(Math.hypot(p.x + 2, p.y - 1, p.z - 10) < 1e-12, JSON.stringify(p));
});

test("topicProblems and expectNoProblems report counts, schema and advertisement", () => {
  const result = { topics: { "/pose": { advertised: true, count: 2, schemaName: "foxglove.PoseInFrame" } } };
  assert.deepEqual(topicProblems(result, "/pose", { minCount: 2, schemaName: "foxglove.PoseInFrame" }), []);
  assert.equal(topicProblems(result, "/pose", { minCount: 3, schemaName: "foxglove.PointCloud" }).length, 2);
  assert.match(topicProblems(result, "/cloud")[0], /not in the result/);
  assert.throws(() => expectNoProblems(["a", "b"], "robot"), /robot: 2 problem\(s\)/);
  assert.doesNotThrow(() => expectNoProblems([]));
});

test("timestampNs and sceneUpdateSummary", () => {
  assert.equal(timestampNs({ seconds: 2, nanos: 5 }), 2000000005n);
  const update = {
    entities: [
      { id: "terrain", frame_id: "map", triangles: [{ points: [{}, {}, {}, {}], indices: [0, 1, 2, 1, 3, 2] }] },
    ],
  };
  assert.deepEqual(sceneUpdateSummary(update), [{ id: "terrain", frameId: "map", vertices: 4, triangles: 2 }]);
});
