// What the curvenets touch, as vertex colours on the meshes.
//
// * Touched points (Show → "touched points"): each vertex coloured by how far the curvenets move
//   it from the skinning-only pose at the shown frame — |deformed − skinning|, both frames in the
//   mesh's local space (view.rs) — neutral (the mesh's own colour) at 0, the strong colour from
//   the threshold on, given in % of the mesh's bounding-box diagonal (at rest).
// * The reach region: while the settings panel's curvenet:profile:dropoffDistance field is
//   focused or typed in, before the value is applied, the vertices inside the reach that value
//   would give the active curvenet (`GET /api/reach`, computed by the server as the deformer
//   pins what is outside) are tinted.
import * as THREE from 'three';
import { api } from './api.js';
import { MESH_COLOR } from './viewport.js';

const NEUTRAL = new THREE.Color(MESH_COLOR);
const STRONG = new THREE.Color(0xff3818);
const REACH = new THREE.Color(0x20e0b0);
// How much of the reach colour a vertex inside the region takes (less over the touched
// colours, which must stay readable), and how dark the vertices beyond it turn.
const REACH_MIX = 0.6, REACH_MIX_TOUCHED = 0.25, BEYOND = 0.4;
export const REACH_PROPERTY = 'curvenet:profile:dropoffDistance';
// Typing pauses this long before the region is asked for.
const DEBOUNCE_MS = 120;

const $ = (id) => document.getElementById(id);
const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);

// Bounding-box diagonal of flat xyz points.
function diagonal(points) {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < points.length; i += 3) {
    for (let k = 0; k < 3; k++) {
      const v = points[i + k];
      if (v < lo[k]) lo[k] = v;
      if (v > hi[k]) hi[k] = v;
    }
  }
  return points.length ? Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) : 0;
}

// Per vertex, the distance between two flat xyz arrays of one mesh.
function displacement(a, b) {
  const n = Math.min(a.length, b.length) / 3;
  const out = new Float32Array(n);
  for (let v = 0; v < n; v++) {
    const i = 3 * v;
    out[v] = Math.hypot(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2]);
  }
  return out;
}

// `hooks`: frame() and skin() (the deformed and skinning-only frames at the shown time, or
// undefined), meshes() (the scene's rest meshes), active() (the settings panel's curvenet),
// reshow() (shows the current frame again, fetching what is missing), settings (the panel's
// element).
export function createOverlay(view, hooks) {
  const touched = { values: new Map(), time: null }; // path -> Float32Array
  const diagonals = new Map(); // path -> rest diagonal
  const reach = { input: null, text: null, answer: null, error: null, pending: false, seq: 0, timer: null };
  const legend = document.createElement('div');
  legend.id = 'overlay-legend';
  legend.hidden = true;
  view.el.appendChild(legend);

  const on = () => $('show-touched').checked;
  // The threshold in % of the diagonal; a value that is not a positive number holds 1 %.
  const percent = () => {
    const p = Number($('touched-threshold').value);
    return p > 0 && Number.isFinite(p) ? p : 1;
  };

  function diagonalOf(path) {
    if (!diagonals.has(path)) {
      const m = hooks.meshes().find((q) => q.path === path);
      diagonals.set(path, m ? diagonal(m.points) : 0);
    }
    return diagonals.get(path);
  }

  // The touched values from the frames shown now (none while either frame is missing).
  function measure() {
    touched.values.clear();
    touched.time = null;
    const frame = hooks.frame(), skin = hooks.skin();
    if (!on() || !frame || !skin) return;
    touched.time = frame.time;
    for (const path of view.meshes.keys()) {
      const d = frame.segments.get(`mesh:${path}`), s = skin.segments.get(`mesh:${path}`);
      if (d && s && d.count === s.count) touched.values.set(path, displacement(d.points, s.points));
    }
  }

  // The reach answer's runs as a per-vertex mask of the mesh it names.
  function reachMask(path, count) {
    const a = reach.answer;
    if (!a || a.mesh !== path) return null;
    const mask = new Uint8Array(count);
    for (let i = 0; i + 1 < a.inside.length; i += 2) mask.fill(1, a.inside[i], Math.min(count, a.inside[i] + a.inside[i + 1]));
    return mask;
  }

  function paint() {
    const limitOf = (path) => percent() / 100 * diagonalOf(path);
    const c = new THREE.Color();
    for (const [path, mesh] of view.meshes) {
      const values = touched.values.get(path);
      const count = mesh.geometry.attributes.position.count;
      const mask = reachMask(path, count);
      if (!values && !mask) {
        view.setVertexColors(path, null);
        continue;
      }
      const colors = new Float32Array(3 * count);
      const limit = limitOf(path);
      for (let v = 0; v < count; v++) {
        const d = values ? values[v] ?? 0 : 0;
        // Exactly neutral where nothing moved; saturated from the threshold on.
        const t = d > 0 ? (limit > 0 ? Math.min(1, d / limit) : 1) : 0;
        c.copy(NEUTRAL).lerp(STRONG, t);
        if (mask && mask[v]) c.lerp(REACH, values ? REACH_MIX_TOUCHED : REACH_MIX);
        else if (mask) c.multiplyScalar(BEYOND);
        colors[3 * v] = c.r; colors[3 * v + 1] = c.g; colors[3 * v + 2] = c.b;
      }
      view.setVertexColors(path, colors);
    }
    showLegend();
  }

  function showLegend() {
    const parts = [];
    if (on()) {
      const p = percent();
      let moved = 0, largest = 0, of = 0;
      const units = [];
      for (const [path, values] of touched.values) {
        const limit = p / 100 * diagonalOf(path);
        for (const d of values) { if (d >= limit) moved++; largest = Math.max(largest, d / (diagonalOf(path) || 1)); }
        of += values.length;
        units.push(limit.toPrecision(3));
      }
      const ramp = `linear-gradient(to right, #${NEUTRAL.getHexString()}, #${STRONG.getHexString()})`;
      const what = touched.time === null ? 'waiting for the frames'
        : `${moved} of ${of} points moved ≥ ${p} %; largest ${(100 * largest).toFixed(2)} % of the diagonal`;
      parts.push(`<div class="legend-title">moved by curvenets, from skinning alone</div>
        <div class="legend-ramp" style="background: ${ramp}"></div>
        <div class="legend-scale"><span>0</span><span>≥ ${p} % of the diagonal${units.length === 1 ? ` (${units[0]})` : ''}</span></div>
        <div class="legend-note" id="touched-summary">${what}</div>`);
    }
    if (reach.input) {
      const a = reach.answer;
      const swatch = `<span class="legend-swatch" style="background: #${REACH.getHexString()}"></span>`;
      const what = reach.error ? esc(reach.error)
        : !a ? 'asking…'
        : a.reach === 'unlimited' ? `no limit: all ${a.points} points`
        : `${a.count} of ${a.points} points; ${a.reach === 'derived' ? 'derived reach, largest part' : 'reach'} ${a.radius.toPrecision(3)}`;
      parts.push(`<div class="legend-title">${swatch} inside the reach (${reach.text === null || reach.text.trim() === '' ? 'as set' : esc(reach.text.trim())}); dimmed: beyond it</div>
        <div class="legend-note" id="reach-summary">${what}</div>`);
    }
    legend.hidden = parts.length === 0;
    legend.innerHTML = parts.join('');
  }

  // The region for the text in the field being edited.
  function askReach() {
    clearTimeout(reach.timer);
    const input = reach.input, net = hooks.active();
    if (!input || !net) return;
    const text = input.value;
    const seq = ++reach.seq;
    reach.pending = true;
    showLegend();
    reach.timer = setTimeout(async () => {
      let answer = null, error = null;
      try { answer = await api.reach(net, text); } catch (e) { error = e.message; }
      if (seq !== reach.seq || reach.input !== input) return; // a later keystroke or a blur won
      Object.assign(reach, { text, answer, error, pending: false });
      paint();
      view.render();
    }, DEBOUNCE_MS);
  }

  function endReach() {
    if (!reach.input) return;
    clearTimeout(reach.timer);
    Object.assign(reach, { input: null, text: null, answer: null, error: null, pending: false });
    reach.seq++;
    paint();
    view.render();
  }

  const isReachField = (el) => el?.dataset?.property === REACH_PROPERTY;
  hooks.settings.addEventListener('focusin', (e) => {
    if (!isReachField(e.target)) return;
    reach.input = e.target;
    askReach();
  });
  hooks.settings.addEventListener('input', (e) => { if (isReachField(e.target) && reach.input === e.target) askReach(); });
  hooks.settings.addEventListener('focusout', (e) => { if (reach.input === e.target) endReach(); });

  $('show-touched').addEventListener('change', () => {
    // The skinning-only frame is fetched only when something shows it: ask for the frame again.
    if (on() && !hooks.skin()) return hooks.reshow();
    update();
    view.render();
  });
  $('touched-threshold').addEventListener('input', () => { paint(); view.render(); });

  // After the meshes show a new frame (app.js's showMeshes): measure again and colour. An edit
  // re-renders the settings panel, so a field being previewed may be gone: the preview ends.
  function update() {
    if (reach.input && (!reach.input.isConnected || document.activeElement !== reach.input)) {
      clearTimeout(reach.timer);
      Object.assign(reach, { input: null, text: null, answer: null, error: null, pending: false });
      reach.seq++;
    }
    measure();
    paint();
  }

  return {
    update,
    // Whether the frames shown need the skinning-only pose.
    wantsSkinning: on,
    // For tests: the displacements coloured (mesh units, per vertex), the colours set, and the
    // reach region shown.
    touched: () => ({
      on: on(), time: touched.time, percent: percent(),
      meshes: [...touched.values].map(([path, values]) => ({
        path, diagonal: diagonalOf(path), limit: percent() / 100 * diagonalOf(path), values: Array.from(values),
      })),
    }),
    colors: (path) => view.vertexColors(path),
    reachRegion: () => ({
      shown: !!reach.input, pending: reach.pending, text: reach.text, error: reach.error,
      mesh: reach.answer?.mesh ?? null, reach: reach.answer?.reach ?? null, radius: reach.answer?.radius ?? null,
      count: reach.answer?.count ?? null, points: reach.answer?.points ?? null,
    }),
  };
}
