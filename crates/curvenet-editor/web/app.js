// The editor page: tools send operations; the server's answer is the only truth shown.
import * as THREE from 'three';
import { api, fetchFrame } from './api.js';
import { Viewport } from './viewport.js';
import { renderSettings } from './settings.js';

const $ = (id) => document.getElementById(id);
const view = new Viewport($('viewport'));
// The joint search and the create panel's proposal (names.js), loaded with the second wave of
// modules below; until then Bind sends the name as typed and nothing is proposed.
let jointSearch = { resolve: async () => $('joint').value };
let proposal = { propose: async () => null };
const state = {
  scene: null, status: null, time: 0, shownTime: null, frames: new Map(), skinFrames: new Map(), hidden: new Set(),
  mergeRadii: new Map(),
  profileFrames: new Map(),
  selected: new Set(), spline: null, drag: null, active: null, drawFrom: null, playing: false, lastError: null, ready: false,
};

function message(text, ok = false) {
  $('message').textContent = text ?? '';
  $('message').className = ok ? 'ok' : '';
  if (!ok) state.lastError = text;
}

function setStatus(s) {
  state.status = s;
  $('layer').textContent = s.layerShown ?? s.layer;
  $('unsaved').hidden = !s.dirty;
  document.title = `${s.dirty ? '● ' : ''}curvenet edit — ${s.layer}`;
  $('undo').disabled = !s.canUndo;
  $('redo').disabled = !s.canRedo;
  if (s.evalError) message(s.evalError);
}

function nets() { return state.scene?.curvenets ?? []; }

// Drawing happens on the pose curvenets are drawn in (the stage at rest); other tools show the
// evaluated frame.
function drawPose() { return tool() === 'draw' || state.drag !== null; }

// What the meshes show: `deformed` (what a bake writes), `skinning` (linear blend skinning
// alone) or `both` (deformed, with skinning alone ghosted over it).
function pose() { return document.querySelector('input[name="pose"]:checked').value; }

function showMeshes() {
  const frame = state.frames.get(state.shownTime);
  const skin = state.skinFrames.get(state.shownTime);
  if (drawPose()) view.setFrame(null, state.scene.meshes);
  else if (pose() === 'skinning' && skin) view.setFrame(skin);
  else if (frame) view.setFrame(frame);
  view.setGhost(!drawPose() && pose() === 'both' ? skin : null);
  overlay.update();
}

function visibleNets() { return nets().filter((n) => !state.hidden.has(n.path)); }

// The profile frames of the visible curvenets at the shown frame, when asked for (cached until
// the next edit; a curvenet without a profile deformer has none).
async function showProfileFrames() {
  const t = state.shownTime;
  if (!$('show-frames').checked || drawPose() || t === null) return view.setProfileFrames([]);
  if (!state.profileFrames.has(t)) {
    state.profileFrames.set(t, Promise.all(nets().map((n) => api.profileFrames(t, n.path).catch(() => null))));
  }
  const answers = await state.profileFrames.get(t);
  if (state.shownTime !== t || !$('show-frames').checked) return;
  view.setProfileFrames(answers.filter((a) => a && !state.hidden.has(a.curvenet)));
  view.render();
}

// The draw tool shows, around each knot of the active curvenet, the distance within which a
// click merges into that knot (the library's rule, `GET /api/merge-radii`; cached until an edit).
function mergeRadii() {
  if (tool() !== 'draw' || !state.active) return null;
  const got = state.mergeRadii.get(state.active);
  if (got === undefined) {
    const net = state.active;
    state.mergeRadii.set(net, null); // asked for
    api.mergeRadii(net).then((r) => { state.mergeRadii.set(net, r); redrawNets(); }, (e) => message(e.message));
  }
  return got ?? null;
}

function redrawNets() {
  showProfileFrames();
  view.setCurvenets(visibleNets(), drawPose() ? null : state.frames.get(state.shownTime), state.selected, state.active,
    mergeRadii());
  view.render();
  const sel = [...state.selected];
  $('selection').textContent = sel.length ? `selected: ${sel.join(', ')}`
    : state.spline ? `spline ${state.spline.index} of ${state.spline.net}` : 'no knots selected';
  animator.update();
}

// Animator mode (the "animate" tool): a gizmo on the one selected knot keys its adjustment.
// Loaded after the page's first modules (see the start below); until then, inert.
let animator = { update() {}, hovering: () => false, describe: () => ({ attached: false, mode: null, knot: null }) };
const animatorHooks = {
  on: () => tool() === 'animate',
  knot: () => {
    const sel = [...state.selected];
    return sel.length === 1 ? view.knots.find((k) => `${k.net}#${k.index}` === sel[0]) ?? null : null;
  },
  time: () => state.time,
  send: (body) => { state.active = body.curvenet; return run(api.op(body)); },
  status: () => state.status,
};

// The touched-points overlay and the reach region (overlay.js), loaded with the animator.
let overlay = { update() {}, wantsSkinning: () => false, touched: () => null, colors: () => null, reachRegion: () => null };
const overlayHooks = {
  frame: () => state.frames.get(state.shownTime),
  skin: () => state.skinFrames.get(state.shownTime),
  meshes: () => state.scene?.meshes ?? [],
  active: () => state.active,
  reshow: () => showTime(state.time),
  settings: $('settings'),
};

async function loadScene(first = false) {
  const scene = await api.scene(first);
  if (!first) scene.meshes = state.scene.meshes;
  state.scene = scene;
  setStatus(scene.status);
  if (first) {
    view.setMeshes(scene.meshes);
    const t = $('time');
    t.min = scene.time.start; t.max = scene.time.end; t.value = scene.time.start;
    state.time = scene.time.start;
    $('new-mesh').innerHTML = scene.meshes.map((m) => `<option>${m.path}</option>`).join('');
    proposal.propose();
  }
  if (!nets().some((n) => n.path === state.active)) state.active = nets()[0]?.path ?? null;
  $('net').innerHTML = nets().map((n) => `<option ${n.path === state.active ? 'selected' : ''}>${n.path}</option>`).join('');
  // Drop selections of knots that no longer exist.
  const live = new Set(nets().flatMap((n) => n.knots.map((k) => `${n.path}#${k}`)));
  for (const s of [...state.selected]) if (!live.has(s)) state.selected.delete(s);
  state.spline = null;
  showNetPanels();
  redrawNets();
  if (first) view.frame();
}

// The settings of the active curvenet, and a visibility box per curvenet.
function showNetPanels() {
  const active = nets().find((n) => n.path === state.active);
  $('settings-net').textContent = active?.path ?? '';
  // A refused value leaves the panel showing what the curvenet still holds.
  const send = (values) => op({ op: 'set', values }).then((r) => { if (!r) showNetPanels(); });
  renderSettings($('settings'), state.scene.settings, active, send);
  $('net-visibility').innerHTML = '';
  for (const n of nets()) {
    const label = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = !state.hidden.has(n.path);
    box.dataset.net = n.path;
    box.onchange = () => {
      if (box.checked) state.hidden.delete(n.path); else state.hidden.add(n.path);
      redrawNets();
    };
    label.append(box, ` ${n.path}`);
    $('net-visibility').appendChild(label);
  }
}

async function showTime(t) {
  state.time = t;
  $('time-label').textContent = `frame ${t}`;
  let frame = state.frames.get(t);
  if (!frame) {
    frame = await fetchFrame(t);
    state.frames.set(t, frame);
  }
  if ((pose() !== 'deformed' || overlay.wantsSkinning()) && !state.skinFrames.has(t)) state.skinFrames.set(t, await fetchFrame(t, 'skinning'));
  if (state.time !== t) return; // a later scrub won
  state.shownTime = t;
  showMeshes();
  view.setJoints(frame.skeletons, $('show-joints').checked);
  if (frame.error) message(frame.error);
  redrawNets();
}

// Every edit goes through here: send, then show what the server says now.
async function run(promise, after) {
  state.busy = true;
  try {
    const r = await promise;
    if (r.status) setStatus(r.status);
    message('', true);
    if (r.status?.evalError) message(r.status.evalError);
    await loadScene();
    // The server re-bound the deformers on the pending edit: every cached frame is stale.
    state.frames.clear();
    state.mergeRadii.clear();
    state.skinFrames.clear();
    state.profileFrames.clear();
    await showTime(state.time);
    if (after) after(r);
    refreshDiff();
    refreshCheck(); // of the pending state
    return r;
  } catch (e) {
    message(e.message);
    return null;
  } finally {
    state.busy = false;
  }
}

async function refreshDiff() {
  try {
    const d = await api.diff();
    $('changes').textContent = d.changes.length
      ? d.changes.map((c) => `${c.curvenet}: ${c.detail} [${c.kind}]`).join('\n')
      : 'no curvenet changes';
  } catch (e) { $('changes').textContent = e.message; }
}

async function refreshCheck() {
  try {
    const c = await api.check();
    const ul = $('check');
    ul.innerHTML = '';
    for (const f of c.report.findings) {
      const li = document.createElement('li');
      li.textContent = `${f.prim ?? ''}${f.property ? '.' + f.property : ''}: ${f.message} [${f.code}]`;
      li.onclick = () => { if (nets().some((n) => n.path === f.prim)) { state.active = f.prim; loadScene(); } };
      ul.appendChild(li);
    }
    if (!c.report.findings.length) ul.innerHTML = '<li>no problems found</li>';
  } catch (e) { $('check').textContent = e.message; }
}

function selectedKnots() {
  return [...state.selected].filter((s) => s.startsWith(state.active + '#')).map((s) => Number(s.split('#')[1]));
}

function tool() { return document.querySelector('input[name="tool"]:checked').value; }

// Clicks (not drags: those navigate) on the canvas.
let down = null;
const canvas = view.renderer.domElement;
canvas.addEventListener('pointerdown', (e) => { down = e.button === 0 && !e.altKey ? [e.clientX, e.clientY] : null; });
// Pressing on a knot with the select tool drags it (a slide) instead of orbiting: decided in the
// capture phase, before OrbitControls sees the press. The drag runs in the drawn pose, where the
// session's surface is.
// Pressing off a knot (or with Shift) starts a box selection instead, as in a DCC viewport;
// Alt+LMB still orbits.
canvas.addEventListener('pointerdown', (e) => {
  if (tool() !== 'select' || e.button !== 0 || e.altKey) return;
  const k = view.pickKnot(e.clientX, e.clientY);
  view.controls.enabled = false;
  canvas.setPointerCapture(e.pointerId);
  if (!k || e.shiftKey) {
    state.box = { x0: e.clientX, y0: e.clientY, x1: e.clientX, y1: e.clientY, add: e.shiftKey };
    return;
  }
  state.drag = { net: k.net, index: k.index };
  showMeshes();
  redrawNets();
}, { capture: true });
canvas.addEventListener('pointermove', (e) => {
  if (!state.box) return;
  Object.assign(state.box, { x1: e.clientX, y1: e.clientY });
  showMarquee(state.box);
});

function showMarquee(b) {
  const m = $('marquee');
  m.hidden = !b;
  if (!b) return;
  const r = $('viewport').getBoundingClientRect();
  Object.assign(m.style, {
    left: `${Math.min(b.x0, b.x1) - r.left}px`, top: `${Math.min(b.y0, b.y1) - r.top}px`,
    width: `${Math.abs(b.x1 - b.x0)}px`, height: `${Math.abs(b.y1 - b.y0)}px`,
  });
}

// The knots whose screen position lies in the box: they replace the selection, or join it with
// Shift. The active curvenet follows the selection when it has none of the boxed knots.
function boxSelect(b) {
  const [xa, xb] = [Math.min(b.x0, b.x1), Math.max(b.x0, b.x1)];
  const [ya, yb] = [Math.min(b.y0, b.y1), Math.max(b.y0, b.y1)];
  const inside = view.knots.filter((k) => {
    const [x, y] = view.project(k.world);
    return x >= xa && x <= xb && y >= ya && y <= yb;
  });
  if (!b.add) state.selected.clear();
  for (const k of inside) state.selected.add(`${k.net}#${k.index}`);
  state.spline = null;
  if (inside.length && !inside.some((k) => k.net === state.active)) {
    state.active = inside[0].net;
    $('net').value = state.active;
  }
  redrawNets();
}

canvas.addEventListener('pointerup', async (e) => {
  if (state.box) {
    const b = state.box;
    state.box = null;
    view.controls.enabled = true;
    showMarquee(null);
    if (Math.hypot(b.x1 - b.x0, b.y1 - b.y0) > 4) {
      down = null;
      return boxSelect(b);
    }
    // Not dragged: a click (below).
  }
  const drag = state.drag;
  if (drag) {
    view.controls.enabled = true;
    const moved = down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4;
    const from = view.knots.find((k) => k.net === drag.net && k.index === drag.index);
    const hit = moved && view.pickSurface(e.clientX, e.clientY);
    if (moved) down = null;
    if (hit && from) {
      state.active = drag.net;
      await run(api.op({ op: 'slide', curvenet: drag.net, knot: drag.index, by: hit.point.clone().sub(from.world).toArray() }));
    } else if (moved) {
      message('slide: release the knot on the mesh');
    }
    state.drag = null;
    showMeshes();
    redrawNets();
    if (moved) return;
  }
  if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return;
  down = null;
  if (tool() === 'draw') return drawClick(e);
  if (tool() === 'animate' && animator.hovering()) return; // a click on the gizmo
  const k = view.pickKnot(e.clientX, e.clientY);
  if (!e.shiftKey) state.selected.clear();
  // Not on a knot: a curve picks its spline (for split and delete).
  state.spline = k ? null : view.pickSpline(e.clientX, e.clientY);
  if (state.spline && state.spline.net !== state.active) { state.active = state.spline.net; $('net').value = state.active; }
  if (k) {
    const key = `${k.net}#${k.index}`;
    if (e.shiftKey && state.selected.has(key)) state.selected.delete(key); else state.selected.add(key);
    if (k.net !== state.active) { state.active = k.net; $('net').value = k.net; }
  }
  redrawNets();
});

async function drawClick(e) {
  if (!state.active) return message('create or pick a curvenet to draw on');
  const hit = view.pickSurface(e.clientX, e.clientY);
  if (!hit) return message('click on the mesh to draw');
  const p = hit.point.toArray();
  // From the previous click, else from a selected knot; the server snaps and merges.
  let from = state.drawFrom;
  if (!from) {
    const k = view.knots.find((q) => state.selected.has(`${q.net}#${q.index}`) && q.net === state.active);
    if (k) from = k.world.toArray();
  }
  state.drawFrom = p;
  if (!from) return message('first point set: click again to draw a spline', true);
  await run(api.op({ op: 'draw', curvenet: state.active, strokes: [[from, p]] }));
}

function op(body) { return run(api.op({ curvenet: state.active, ...body })); }

$('merge').onclick = () => op({ op: 'merge', knots: selectedKnots() });
$('separate').onclick = () => { const k = selectedKnots(); if (k.length === 1) op({ op: 'separate', knot: k[0] }); else message('separate: select one knot'); };
$('split').onclick = () => {
  const s = state.spline;
  if (!s) return message('split: click on a curve first');
  op({ op: 'split', spline: s.index, near: s.point.toArray() });
};
$('delete-spline').onclick = () => {
  if (!state.spline) return message('delete spline: click on a curve first');
  op({ op: 'delete-spline', splines: [state.spline.index] });
};
$('unbind').onclick = () => op({ op: 'unbind', knots: selectedKnots() });
$('bind-skin').onclick = () => op({ op: 'bind-skin', knots: selectedKnots() });
// The typed name goes out as the full path it resolves to; the answer names the joints bound.
$('bind').onclick = async () => {
  const joint = await jointSearch.resolve();
  const r = await op({ op: 'bind', knots: selectedKnots(), joints: [{ joint, weight: Number($('weight').value) }] });
  if (r?.result?.joints) message(`bound to ${r.result.joints.map(([j]) => j).join(', ')}`, true);
};
$('create').onclick = () => {
  const body = { op: 'create', curvenet: $('new-path').value, mesh: $('new-mesh').value, basis: $('new-basis').value };
  if ($('new-deformer').value) body.deformer = $('new-deformer').value;
  if ($('new-rest-pose').value) body.restPose = $('new-rest-pose').value;
  run(api.op(body), () => { state.active = body.curvenet; loadScene(); proposal.propose(); });
};
$('net').onchange = () => { state.active = $('net').value; state.drawFrom = null; showNetPanels(); redrawNets(); };
$('mirror').onclick = () => {
  const body = { op: 'mirror' };
  const axis = { x: [1, 0, 0], y: [0, 1, 0], z: [0, 0, 1] }[$('mirror-plane').value];
  if (axis) Object.assign(body, { normal: axis, point: [0, 0, 0] });
  if ($('mirror-scope').value === 'spline') {
    if (!state.spline) return message('mirror: click on a curve first (or mirror all splines)');
    body.splines = [state.spline.index];
  }
  op(body);
};
document.querySelectorAll('input[name="pose"]').forEach((r) => { r.onchange = () => showTime(state.time); });
$('undo').onclick = () => run(api.undo());
$('redo').onclick = () => run(api.redo());
$('save').onclick = () => run(api.save(), (r) => { refreshCheck(); message(r.saved?.message ?? 'saved', true); });
$('refresh-diff').onclick = refreshDiff;
$('refresh-check').onclick = refreshCheck;
$('show-joints').onchange = () => { view.joints.visible = $('show-joints').checked; view.render(); };
$('show-frames').onchange = () => showProfileFrames();
$('show-handles').onchange = () => { view.showHandles = $('show-handles').checked; redrawNets(); };
document.querySelectorAll('input[name="tool"]').forEach((r) => {
  r.onchange = () => { state.drawFrom = null; showMeshes(); redrawNets(); };
});
$('time').oninput = () => showTime(Number($('time').value));

// Playback at the stage's rate: timeCodesPerSecond time codes per second, one frame at a time.
$('play').onclick = () => {
  state.playing = !state.playing;
  $('play').textContent = state.playing ? '❚❚' : '▶';
  let last = performance.now();
  const step = async (now) => {
    if (!state.playing) return;
    const rate = state.scene.time.timeCodesPerSecond || 24;
    if (now - last >= 1000 / rate) {
      last = now;
      const { start, end } = state.scene.time;
      const t = state.time + 1 > end ? start : state.time + 1;
      $('time').value = t;
      await showTime(t);
    }
    requestAnimationFrame(step);
  };
  requestAnimationFrame(step);
};

window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'INPUT' && e.target.type !== 'radio' && e.target.type !== 'checkbox') return;
  const mod = e.ctrlKey || e.metaKey;
  if (mod && e.key.toLowerCase() === 'z') { e.preventDefault(); (e.shiftKey ? $('redo') : $('undo')).click(); }
  else if (mod && e.key.toLowerCase() === 's') { e.preventDefault(); $('save').click(); }
  else if (e.key === 'f' || e.key === 'F') {
    const sel = view.knots.filter((k) => state.selected.has(`${k.net}#${k.index}`)).map((k) => k.world);
    view.frame(sel);
  } else if (e.key === 'Escape') { state.drawFrom = null; state.selected.clear(); redrawNets(); }
});

window.addEventListener('beforeunload', (e) => {
  if (state.status?.dirty) { e.preventDefault(); e.returnValue = ''; }
});

// For browser tests: project world points to client pixels, and read what is shown.
window.curvenetTest = {
  project: (x, y, z) => view.project(new THREE.Vector3(x, y, z)),
  state: () => ({
    ready: state.ready, busy: !!state.busy, time: state.time, shownTime: state.shownTime, dirty: state.status?.dirty,
    active: state.active, selected: [...state.selected], spline: state.spline && { net: state.spline.net, index: state.spline.index }, lastError: state.lastError,
    curvenets: nets().map((n) => ({ path: n.path, knots: n.knots.length, splines: n.splines.length })),
  }),
  // The displayed mesh's points, in its local space (as `curvenet bake` writes them).
  meshPoints: (path) => Array.from(view.meshes.get(path).geometry.attributes.position.array),
  showTime: (t) => { $('time').value = t; return showTime(t); },
  // World samples along each spline of a curvenet, as drawn.
  splines: (path) => view.splines.filter((s) => s.net === path).map((s) => s.pts.map((q) => q.toArray())),
  knots: (path) => view.knots.filter((k) => k.net === path).map((k) => ({ index: k.index, world: k.world.toArray() })),
  coverage: () => view.coverage(),
  gizmo: () => animator.describe(),
  ghostVisible: (path) => !!view.ghosts.get(path)?.visible,
  // The merge spheres the draw tool shows: knot and world radius each.
  mergeSpheres: () => view.mergeSpheres.map((m) => ({ index: m.index, radius: m.radius, world: m.world.toArray() })),
  // Line segments the profile frames overlay draws.
  // The touched-points overlay: per mesh, the displacement of each point from skinning alone
  // (mesh units) and the threshold; the colours set on a mesh; the reach region shown.
  touched: () => overlay.touched(),
  meshColors: (path) => overlay.colors(path),
  reach: () => overlay.reachRegion(),
  frameLines: () => view.frames.children.reduce((n, l) => n + l.geometry.attributes.position.count / 2, 0),
  // After an operation sent straight to the API (fetch('/api/op')), show what the server holds
  // now, as after an edit made with the tools: scene, frames, changes and check again.
  refresh: () => run(api.status().then((status) => ({ status }))).then((r) => !!r),
  // Frames world points as the F key frames the selected knots (every mesh without points),
  // looking along the current direction or from `from` (a world direction towards the camera).
  frame: (points, from) => {
    if (from) view.camera.position.copy(view.controls.target).add(new THREE.Vector3(...from));
    view.frame(points?.map(([x, y, z]) => new THREE.Vector3(x, y, z)));
  },
};

(async () => {
  try {
    // A second wave of modules, on connections the first wave opened: tiny_http (the server)
    // can leave one of many connections opened at once waiting for seconds.
    animator = (await import('./animate.js')).createAnimator(view, animatorHooks);
    overlay = (await import('./overlay.js')).createOverlay(view, overlayHooks);
    const names = await import('./names.js');
    jointSearch = names.createJointSearch(() => state.active);
    proposal = names.createProposal();
    await loadScene(true);
    await showTime(state.time);
    refreshDiff();
    refreshCheck();
  } catch (e) {
    message(e.message);
  }
  state.ready = true;
})();
