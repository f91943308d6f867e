// Value checks on what conformance.mjs recorded (result.json): the decoded messages are protobufjs
// toObject output (snake_case field names, int64 as numbers, bytes as base64, enums as names, defaults on).
// Every *Problems function returns a list of strings, empty when the value is as expected, so a CTest
// script can collect them and fail once with all of them:
//
//   import { loadResult, topicProblems, poseInFrameProblems, expectNoProblems } from "./check.mjs";
//   const result = loadResult("result.json");
//   expectNoProblems([...topicProblems(result, "/pose", { minCount: 5, schemaName: "foxglove.PoseInFrame" }),
//                     ...poseInFrameProblems(result.topics["/pose"].last.message, { frameId: "map", pose })]);

import fs from "node:fs";

// The parsed result.json.
export function loadResult(path) {
  return JSON.parse(fs.readFileSync(path, "utf8"));
}

// Throws one Error listing every problem (prefixed by `context`) when there is any.
export function expectNoProblems(problems, context = "conformance check") {
  if (problems.length > 0) throw new Error(`${context}: ${problems.length} problem(s):\n  ${problems.join("\n  ")}`);
}

// The recorded topic exists, was advertised with schemaName (when given) and got at least minCount messages.
export function topicProblems(result, topic, { minCount = 1, schemaName } = {}) {
  const t = result.topics?.[topic];
  if (!t) return [`${topic}: not in the result (was it in --topics?)`];
  const problems = [];
  if (!t.advertised) problems.push(`${topic}: never advertised`);
  if (schemaName !== undefined && t.schemaName !== schemaName) {
    problems.push(`${topic}: schema ${t.schemaName}, expected ${schemaName}`);
  }
  if (t.count < minCount) problems.push(`${topic}: ${t.count} messages, expected at least ${minCount}`);
  return problems;
}

// google.protobuf.Timestamp {seconds, nanos} as BigInt nanoseconds.
export function timestampNs(ts) {
  return BigInt(ts?.seconds ?? 0) * 1000000000n + BigInt(ts?.nanos ?? 0);
}

function vectorProblems(actual, expected, tolerance, where) {
  const d = Math.hypot(actual.x - expected.x, actual.y - expected.y, actual.z - expected.z);
  if (d <= tolerance) return [];
  return [`${where}: off by ${d} (tolerance ${tolerance}): got ${fmt(actual)}, expected ${fmt(expected)}`];
}

function fmt(v) {
  return `(${["x", "y", "z", "w"].filter((k) => k in v).map((k) => v[k]).join(", ")})`;
}

// The angle in radians between two rotations given as quaternions {x, y, z, w} (q and -q are the same).
export function quaternionAngleRad(a, b) {
  const na = Math.hypot(a.x, a.y, a.z, a.w);
  const nb = Math.hypot(b.x, b.y, b.z, b.w);
  const dot = Math.abs(a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w) / (na * nb);
  return 2 * Math.acos(Math.min(1, dot));
}

function rotationProblems(actual, expected, angleTolRad, where) {
  if (!(Math.hypot(actual.x, actual.y, actual.z, actual.w) > 0)) return [`${where}: zero quaternion`];
  const angle = quaternionAngleRad(actual, expected);
  if (angle <= angleTolRad) return [];
  return [
    `${where}: ${angle} rad from the expected rotation (tolerance ${angleTolRad}): ` +
      `got ${fmt(actual)}, expected ${fmt(expected)}`,
  ];
}

// A decoded foxglove.Pose against {position: {x,y,z}, orientation: {x,y,z,w}}.
export function poseProblems(actual, expected, { positionTolM = 1e-6, angleTolRad = 1e-6, where = "pose" } = {}) {
  if (!actual) return [`${where}: missing`];
  return [
    ...vectorProblems(actual.position, expected.position, positionTolM, `${where}.position`),
    ...rotationProblems(actual.orientation, expected.orientation, angleTolRad, `${where}.orientation`),
  ];
}

// A decoded foxglove.PoseInFrame against {frameId, pose, timestampNs (BigInt, optional)}.
export function poseInFrameProblems(actual, expected, tolerances = {}) {
  const problems = [];
  if (expected.frameId !== undefined && actual.frame_id !== expected.frameId) {
    problems.push(`frame_id "${actual.frame_id}", expected "${expected.frameId}"`);
  }
  if (expected.timestampNs !== undefined && timestampNs(actual.timestamp) !== expected.timestampNs) {
    problems.push(`timestamp ${timestampNs(actual.timestamp)} ns, expected ${expected.timestampNs} ns`);
  }
  return [...problems, ...poseProblems(actual.pose, expected.pose, tolerances)];
}

// A decoded foxglove.FrameTransform against {parentFrameId, childFrameId, translation, rotation}.
export function frameTransformProblems(actual, expected, { positionTolM = 1e-6, angleTolRad = 1e-6 } = {}) {
  const problems = [];
  for (const [field, key] of [["parent_frame_id", "parentFrameId"], ["child_frame_id", "childFrameId"]]) {
    if (expected[key] !== undefined && actual[field] !== expected[key]) {
      problems.push(`${field} "${actual[field]}", expected "${expected[key]}"`);
    }
  }
  if (!actual.translation) problems.push("translation: missing");
  else problems.push(...vectorProblems(actual.translation, expected.translation, positionTolM, "translation"));
  if (!actual.rotation) problems.push("rotation: missing");
  else problems.push(...rotationProblems(actual.rotation, expected.rotation, angleTolRad, "rotation"));
  return problems;
}

const READERS = {
  UINT8: [1, (v, o) => v.getUint8(o)],
  INT8: [1, (v, o) => v.getInt8(o)],
  UINT16: [2, (v, o) => v.getUint16(o, true)],
  INT16: [2, (v, o) => v.getInt16(o, true)],
  UINT32: [4, (v, o) => v.getUint32(o, true)],
  INT32: [4, (v, o) => v.getInt32(o, true)],
  FLOAT32: [4, (v, o) => v.getFloat32(o, true)],
  FLOAT64: [8, (v, o) => v.getFloat64(o, true)],
};

function rotate(q, p) {
  // p' = q p q*, expanded (t = 2 q_v x p; p' = p + w t + q_v x t)
  const tx = 2 * (q.y * p.z - q.z * p.y);
  const ty = 2 * (q.z * p.x - q.x * p.z);
  const tz = 2 * (q.x * p.y - q.y * p.x);
  return {
    x: p.x + q.w * tx + (q.y * tz - q.z * ty),
    y: p.y + q.w * ty + (q.z * tx - q.x * tz),
    z: p.z + q.w * tz + (q.x * ty - q.y * tx),
  };
}

// The points of a decoded foxglove.PointCloud as objects with every field by name; x, y, z in frame_id
// (PointCloud.pose applied). Throws when the layout is inconsistent.
export function pointCloudPoints(cloud) {
  const data = Buffer.from(cloud.data ?? "", "base64");
  const stride = cloud.point_stride;
  if (stride === 0 ? data.length !== 0 : data.length % stride !== 0) {
    throw new Error(`PointCloud: data is ${data.length} bytes, not a multiple of point_stride ${stride}`);
  }
  const view = new DataView(data.buffer, data.byteOffset, data.byteLength);
  const fields = cloud.fields.map((f) => {
    const reader = READERS[f.type];
    if (!reader) throw new Error(`PointCloud: field ${f.name} has type ${f.type}`);
    if (f.offset + reader[0] > stride) {
      throw new Error(`PointCloud: field ${f.name} does not fit in point_stride ${stride}`);
    }
    return { name: f.name, offset: f.offset, read: reader[1] };
  });
  const position = cloud.pose?.position ?? { x: 0, y: 0, z: 0 };
  const q0 = cloud.pose?.orientation ?? { x: 0, y: 0, z: 0, w: 1 };
  const n = Math.hypot(q0.x, q0.y, q0.z, q0.w) || 1;
  const q = { x: q0.x / n, y: q0.y / n, z: q0.z / n, w: q0.w / n };
  const points = [];
  for (let base = 0; stride > 0 && base < data.length; base += stride) {
    const p = {};
    for (const f of fields) p[f.name] = f.read(view, base + f.offset);
    const r = rotate(q, { x: p.x ?? 0, y: p.y ?? 0, z: p.z ?? 0 });
    p.x = r.x + position.x;
    p.y = r.y + position.y;
    p.z = r.z + position.z;
    points.push(p);
  }
  return points;
}

// Per entity of a decoded foxglove.SceneUpdate: its id and how many vertices and triangles its
// TriangleListPrimitives hold.
export function sceneUpdateSummary(update) {
  return (update.entities ?? []).map((e) => {
    let vertices = 0;
    let triangles = 0;
    for (const t of e.triangles ?? []) {
      vertices += t.points.length;
      triangles += (t.indices.length > 0 ? t.indices.length : t.points.length) / 3;
    }
    return { id: e.id, frameId: e.frame_id, vertices, triangles };
  });
}
