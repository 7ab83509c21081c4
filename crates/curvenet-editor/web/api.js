// The server's API. Every call carries the session token in a header; answers are JSON
// (`{"error": ...}` on failure) except frames, which are binary (layout: curvenet-editor view.rs).
const token = document.querySelector('meta[name="curvenet-token"]').content;

export class ApiError extends Error {}

async function call(method, path, body) {
  const r = await fetch(path, {
    method,
    headers: { 'X-Curvenet-Token': token, ...(body ? { 'Content-Type': 'application/json' } : {}) },
    body: body ? JSON.stringify(body) : undefined,
  });
  const data = await r.json();
  if (!r.ok) throw new ApiError(data.error ?? `${method} ${path}: ${r.status}`);
  return data;
}

export const api = {
  // Meshes (topology, rest points) only when asked: no edit changes them.
  scene: (meshes = true) => call('GET', meshes ? '/api/scene' : '/api/scene?meshes=0'),
  status: () => call('GET', '/api/status'),
  op: (op) => call('POST', '/api/op', op),
  undo: () => call('POST', '/api/undo'),
  redo: () => call('POST', '/api/redo'),
  save: () => call('POST', '/api/save'),
  diff: () => call('GET', '/api/diff'),
  check: () => call('GET', '/api/check'),
  mergeRadii: (net) => call('GET', `/api/merge-radii?curvenet=${encodeURIComponent(net)}`),
  // The bind panel's joint search: matches, and what binding `q` would take (`resolved` or `error`).
  joints: (net, q) => call('GET', `/api/joints?curvenet=${encodeURIComponent(net)}&q=${encodeURIComponent(q)}`),
  // What the create panel proposes for a curvenet on `mesh`: `path`, `restPose`.
  newCurvenet: (mesh) => call('GET', `/api/new-curvenet?mesh=${encodeURIComponent(mesh)}`),
  // The region inside `net`'s profile reach for a dropoffDistance typed as `distance` (omitted
  // or empty: the curvenet's own): `mesh`, `reach`, `radius`, `count` of `points`, `inside` runs.
  reach: (net, distance) => call('GET', `/api/reach?curvenet=${encodeURIComponent(net)}`
    + (distance === undefined || distance === null || String(distance).trim() === '' ? '' : `&distance=${encodeURIComponent(distance)}`)),
  profileFrames: (t, net) => call('GET', `/api/profile-frames?t=${t}&curvenet=${encodeURIComponent(net)}`),
};

// A frame: a u32 header length, the JSON header, padding to 4 bytes, then f32 points.
// `pose`: 'deformed' (what a bake writes) or 'skinning' (skinning alone, meshes only).
export async function fetchFrame(t, pose = 'deformed') {
  const r = await fetch(`/api/frame?t=${t}&pose=${pose}`, { headers: { 'X-Curvenet-Token': token } });
  if (!r.ok) throw new ApiError((await r.json()).error);
  const buf = await r.arrayBuffer();
  const n = new DataView(buf).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const data = new Float32Array(buf, (4 + n + 3) & ~3);
  const segments = new Map();
  for (const s of header.segments) {
    segments.set(`${s.kind}:${s.path}`, { ...s, points: data.subarray(s.offset, s.offset + 3 * s.count) });
  }
  return { time: header.time, segments, skeletons: header.skeletons, error: header.error };
}
