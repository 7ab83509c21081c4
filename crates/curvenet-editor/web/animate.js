// Animator mode: pick a knot, drag it at the current frame with a translate or rotate gizmo
// (three.js TransformControls, world space). On release the drag goes to the server as an
// `adjust-drag`; the server converts it into the knot's frame and keys the knot's
// CurvenetAdjustment in the animation layer (`curvenet edit --anim-layer`).
import * as THREE from 'three';
import { TransformControls } from 'three/addons/controls/TransformControls.js';

const $ = (id) => document.getElementById(id);

// Turns smaller than this (radians) or moves shorter than this (scene units) are a click.
const EPS_TURN = 1e-6, EPS_MOVE = 1e-7;

// `hooks`: on() — whether animator mode is on; knot() — the one selected knot {net, index,
// world} or null; time() — the frame shown; send(op) — apply an operation; status() — the
// server's status (its `animLayer`).
export function createAnimator(view, hooks) {
  const target = new THREE.Object3D();
  view.scene.add(target);
  const gizmo = new TransformControls(view.camera, view.renderer.domElement);
  gizmo.setSize(0.8);
  view.scene.add(gizmo.getHelper());
  gizmo.addEventListener('change', () => view.render());
  let knot = null, start = null;

  gizmo.addEventListener('dragging-changed', (e) => {
    // The gizmo has the mouse: the camera stays put while it drags.
    view.controls.enabled = !e.value;
    if (e.value) {
      start = { p: target.position.clone(), q: target.quaternion.clone(), knot };
      return;
    }
    const s = start;
    start = null;
    if (!s?.knot) return;
    const body = { op: 'adjust-drag', curvenet: s.knot.net, knot: s.knot.index, time: hooks.time() };
    if (gizmo.mode === 'rotate') {
      const turn = target.quaternion.clone().multiply(s.q.clone().invert());
      if (2 * Math.acos(Math.min(1, Math.abs(turn.w))) < EPS_TURN) return;
      body.turn = [turn.x, turn.y, turn.z, turn.w];
    } else {
      const by = target.position.clone().sub(s.p);
      if (by.length() < EPS_MOVE) return;
      body.by = by.toArray();
    }
    hooks.send(body);
  });

  function setMode(mode) {
    gizmo.setMode(mode);
    const radio = document.querySelector(`input[name="gizmo"][value="${mode}"]`);
    if (radio) radio.checked = true;
  }
  document.querySelectorAll('input[name="gizmo"]').forEach((r) => { r.onchange = () => setMode(r.value); });
  // Maya's keys: W move, E rotate.
  window.addEventListener('keydown', (e) => {
    const typing = e.target.tagName === 'INPUT' && e.target.type !== 'radio' && e.target.type !== 'checkbox';
    if (!hooks.on() || e.ctrlKey || e.metaKey || typing) return;
    if (e.key === 'w' || e.key === 'W') setMode('translate');
    else if (e.key === 'e' || e.key === 'E') setMode('rotate');
  });

  // After every redraw: the gizmo sits on the selected knot where the frame shows it.
  function update() {
    const layer = hooks.status()?.animLayer;
    const radio = document.querySelector('input[name="tool"][value="animate"]');
    if (radio) {
      radio.disabled = !layer;
      radio.parentElement.title = layer ? '' : 'start curvenet edit with --anim-layer FILE to key adjustments';
    }
    const note = $('anim-layer');
    note.textContent = layer ? `keys go to ${layer.split(/[\\/]/).pop()}` : 'no animation layer (--anim-layer)';
    note.title = layer ?? '';
    if (gizmo.dragging) return;
    knot = hooks.on() && layer ? hooks.knot() : null;
    if (!knot) {
      gizmo.detach();
      return;
    }
    target.position.copy(knot.world);
    target.quaternion.identity();
    target.updateMatrixWorld();
    if (gizmo.object !== target) gizmo.attach(target);
  }

  return {
    update,
    // Whether the pointer is on the gizmo (a click there is not a pick).
    hovering: () => gizmo.object !== undefined && gizmo.axis !== null,
    describe: () => ({ attached: gizmo.object === target, mode: gizmo.mode, knot: knot && { net: knot.net, index: knot.index } }),
  };
}
