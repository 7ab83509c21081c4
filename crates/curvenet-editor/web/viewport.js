// The 3D view: meshes at the current frame, curvenets with knots and handles, joints; camera
// navigation with DCC habits. It only draws what the server sent; tools live in app.js.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const KNOT = new THREE.Color(0xffd040), KNOT_SEL = new THREE.Color(0xff4060), KNOT_BOUND = new THREE.Color(0x60d0ff);
export const MESH_COLOR = 0x9aa6b8;
const GHOST_COLOR = 0x70c8ff;

// A mesh's points (local space) and transform from a frame segment or the scene's rest mesh.
function setPoints(mesh, s) {
  mesh.geometry.attributes.position.array.set(s.points);
  mesh.geometry.attributes.position.needsUpdate = true;
  mesh.geometry.computeVertexNormals();
  mesh.geometry.computeBoundingSphere();
  mesh.geometry.computeBoundingBox();
  mesh.matrix.fromArray(s.xform);
}

// A spline's span as a Bézier (Catmull-Rom spans converted as curvenet-geom does).
function bezier(basis, p) {
  if (basis !== 'catmullRom') return p;
  const [a, b, c, d] = p;
  return [b, b.clone().addScaledVector(c.clone().sub(a), 1 / 6), c.clone().addScaledVector(d.clone().sub(b), -1 / 6), c];
}

function sample([a, b, c, d], n) {
  const out = [];
  for (let i = 0; i <= n; i++) {
    const t = i / n, s = 1 - t;
    out.push(new THREE.Vector3()
      .addScaledVector(a, s * s * s).addScaledVector(b, 3 * s * s * t)
      .addScaledVector(c, 3 * s * t * t).addScaledVector(d, t * t * t));
  }
  return out;
}

function triangles(counts, indices) {
  const tris = [];
  let at = 0;
  for (const n of counts) {
    for (let k = 1; k + 1 < n; k++) tris.push(indices[at], indices[at + k], indices[at + k + 1]);
    at += n;
  }
  return tris;
}

export class Viewport {
  constructor(el) {
    this.el = el;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    el.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x303236);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(2, 4, 3);
    this.scene.add(sun);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.mouseButtons = { LEFT: THREE.MOUSE.ROTATE, MIDDLE: THREE.MOUSE.DOLLY, RIGHT: THREE.MOUSE.PAN };
    // Maya's bindings with Alt: LMB orbit, MMB pan, RMB zoom. Set before OrbitControls sees
    // the press (capture phase), which reads mouseButtons on pointerdown.
    this.renderer.domElement.addEventListener('pointerdown', (e) => {
      this.controls.mouseButtons = e.altKey
        ? { LEFT: THREE.MOUSE.ROTATE, MIDDLE: THREE.MOUSE.PAN, RIGHT: THREE.MOUSE.DOLLY }
        : { LEFT: THREE.MOUSE.ROTATE, MIDDLE: THREE.MOUSE.DOLLY, RIGHT: THREE.MOUSE.PAN };
    }, { capture: true });
    this.controls.addEventListener('change', () => this.render());
    this.meshes = new Map(); // path -> THREE.Mesh
    this.nets = new THREE.Group();
    this.joints = new THREE.Group();
    this.frames = new THREE.Group(); // the profile frames overlay
    this.scene.add(this.nets, this.joints, this.frames);
    this.knots = []; // {net, index, world: Vector3}
    this.mergeSpheres = [];
    this.showHandles = true;
    new ResizeObserver(() => this.resize()).observe(el);
    this.resize();
  }

  resize() {
    const w = this.el.clientWidth || 1, h = this.el.clientHeight || 1;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() { this.renderer.render(this.scene, this.camera); }

  setMeshes(meshes) {
    for (const m of this.meshes.values()) this.scene.remove(m);
    for (const m of this.ghosts?.values() ?? []) this.scene.remove(m);
    this.meshes.clear();
    // A see-through copy of each mesh, for showing a second pose over the first.
    this.ghosts = new Map();
    for (const m of meshes) {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(m.points), 3));
      g.setIndex(triangles(m.faceVertexCounts, m.faceVertexIndices));
      g.computeVertexNormals();
      const mesh = new THREE.Mesh(g, new THREE.MeshStandardMaterial({ color: MESH_COLOR, side: THREE.DoubleSide, roughness: 0.8 }));
      mesh.matrixAutoUpdate = false;
      mesh.matrix.fromArray(m.xform);
      mesh.userData.path = m.path;
      this.scene.add(mesh);
      this.meshes.set(m.path, mesh);
      const ghost = new THREE.Mesh(g.clone(), new THREE.MeshStandardMaterial({
        color: GHOST_COLOR, side: THREE.DoubleSide, transparent: true, opacity: 0.35, depthWrite: false,
        // Drawn just in front where the two poses coincide, so they do not fight over pixels.
        polygonOffset: true, polygonOffsetFactor: -1, polygonOffsetUnits: -1,
      }));
      ghost.matrixAutoUpdate = false;
      ghost.visible = false;
      ghost.renderOrder = 1;
      this.scene.add(ghost);
      this.ghosts.set(m.path, ghost);
    }
  }

  // The ghosts show `frame`'s meshes (null hides them).
  setGhost(frame) {
    for (const [path, ghost] of this.ghosts) {
      const s = frame?.segments.get(`mesh:${path}`);
      ghost.visible = !!s;
      if (s) setPoints(ghost, s);
    }
  }

  // Per-vertex colours of one mesh (flat linear rgb, one triple per point), or null for the
  // mesh's own colour. The material's colour turns white while they show, so a vertex of the
  // mesh's colour looks as the plain mesh does.
  setVertexColors(path, colors) {
    const mesh = this.meshes.get(path);
    if (!mesh) return;
    const g = mesh.geometry, m = mesh.material;
    if (!colors) {
      if (g.getAttribute('color')) g.deleteAttribute('color');
      if (m.vertexColors) { m.vertexColors = false; m.color.set(MESH_COLOR); m.needsUpdate = true; }
      return;
    }
    let a = g.getAttribute('color');
    if (!a || a.array.length !== colors.length) {
      a = new THREE.BufferAttribute(new Float32Array(colors.length), 3);
      g.setAttribute('color', a);
    }
    a.array.set(colors);
    a.needsUpdate = true;
    if (!m.vertexColors) { m.vertexColors = true; m.color.set(0xffffff); m.needsUpdate = true; }
  }

  // The colours `setVertexColors` set on a mesh (a flat array), or null.
  vertexColors(path) {
    const a = this.meshes.get(path)?.geometry.getAttribute('color');
    return a ? Array.from(a.array) : null;
  }

  // Points (local space) and transform of each mesh at one frame; `rest` (the scene's meshes)
  // instead shows the pose curvenets are drawn in.
  setFrame(frame, rest = null) {
    for (const [path, mesh] of this.meshes) {
      const s = rest ? rest.find((m) => m.path === path) : frame.segments.get(`mesh:${path}`);
      if (s) setPoints(mesh, s);
    }
  }

  // Curvenets: posed by the frame when the server evaluated them, else as drawn. `selected` is a
  // Set of "path#knot". `merge` ({knots, radii}, in the active curvenet's local space): a
  // see-through sphere of each radius around its knot.
  setCurvenets(nets, frame, selected, active, merge = null) {
    this.frameShown = frame;
    this.nets.clear();
    this.knots = [];
    this.mergeSpheres = []; // {index, radius (world), world}
    this.splines = []; // {net, index, pts: world samples}
    for (const net of nets) {
      // Edited curvenets are evaluated too: the server previews the pending edit.
      const posed = frame?.segments.get(`curvenet:${net.path}`);
      const xform = new THREE.Matrix4().fromArray(posed ? posed.xform : net.xform);
      const src = posed ? posed.points : net.points;
      const p = [];
      for (let i = 0; i < src.length; i += 3) p.push(new THREE.Vector3(src[i], src[i + 1], src[i + 2]).applyMatrix4(xform));
      const color = net.path === active ? 0xffa030 : 0xd08020;
      net.splines.forEach((s, index) => {
        const pts = sample(bezier(net.settings.basis, s.map((i) => p[i])), 24);
        this.splines.push({ net: net.path, index, pts });
        this.nets.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color, depthTest: false })));
        if (this.showHandles && net.settings.basis === 'bezier') {
          const h = [p[s[0]], p[s[1]], p[s[3]], p[s[2]]];
          this.nets.add(new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(h), new THREE.LineBasicMaterial({ color: 0x808080, depthTest: false })));
        }
      });
      const kp = [], kc = [];
      for (const k of net.knots) {
        this.knots.push({ net: net.path, index: k, world: p[k] });
        kp.push(p[k].x, p[k].y, p[k].z);
        const c = selected.has(`${net.path}#${k}`) ? KNOT_SEL : net.bound[k] ? KNOT_BOUND : KNOT;
        kc.push(c.r, c.g, c.b);
      }
      if (merge && net.path === active) this.addMergeSpheres(merge, p, xform);
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(kp, 3));
      g.setAttribute('color', new THREE.Float32BufferAttribute(kc, 3));
      const pts = new THREE.Points(g, new THREE.PointsMaterial({ size: 9, sizeAttenuation: false, vertexColors: true, depthTest: false }));
      pts.renderOrder = 2;
      this.nets.add(pts);
    }
  }

  addMergeSpheres(merge, p, xform) {
    const scale = new THREE.Vector3().setFromMatrixScale(xform);
    const s = Math.max(scale.x, scale.y, scale.z);
    const material = new THREE.MeshBasicMaterial({ color: 0x60c0ff, transparent: true, opacity: 0.3, depthWrite: false, depthTest: false });
    merge.knots.forEach((k, i) => {
      const radius = merge.radii[i] * s;
      if (!(radius > 0) || !p[k]) return;
      const ball = new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 8), material);
      ball.position.copy(p[k]);
      ball.renderOrder = 1;
      this.nets.add(ball);
      this.mergeSpheres.push({ index: k, radius, world: p[k] });
    });
  }

  // The profile deformer's frames (`/api/profile-frames` answers): per segment, each side's
  // extent across the curve (its width) and its normal; green the left side, magenta the right.
  setProfileFrames(answers) {
    this.frames.clear();
    const left = [], right = [];
    for (const a of answers) {
      for (const s of a.segments) {
        const at = new THREE.Vector3(...s.at);
        for (const [side, sign, out] of [[s.left, 1, left], [s.right, -1, right]]) {
          const across = new THREE.Vector3(...side.across).multiplyScalar(sign);
          const foot = at.clone().addScaledVector(across, 0.5);
          out.push(at, at.clone().add(across), foot, foot.clone().addScaledVector(new THREE.Vector3(...side.normal), across.length()));
        }
      }
    }
    for (const [pts, color] of [[left, 0x50e070], [right, 0xe050d0]]) {
      if (!pts.length) continue;
      const lines = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color, depthTest: false }));
      lines.renderOrder = 3;
      this.frames.add(lines);
    }
  }

  setJoints(skeletons, visible) {
    this.joints.clear();
    this.joints.visible = visible;
    for (const s of skeletons) {
      const p = s.positions.map((q) => new THREE.Vector3(...q));
      const bones = [];
      s.parents.forEach((parent, i) => { if (parent !== null) bones.push(p[parent], p[i]); });
      this.joints.add(new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(bones), new THREE.LineBasicMaterial({ color: 0x50ff80, depthTest: false })));
      this.joints.add(new THREE.Points(new THREE.BufferGeometry().setFromPoints(p), new THREE.PointsMaterial({ size: 6, sizeAttenuation: false, color: 0x50ff80, depthTest: false })));
    }
  }

  // The share of the canvas not in the background colour (a blank-render check for tests).
  coverage() {
    this.render();
    const src = this.renderer.domElement;
    const c = document.createElement('canvas');
    c.width = src.width; c.height = src.height;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0);
    const px = g.getImageData(0, 0, c.width, c.height).data;
    const bg = this.scene.background;
    let hit = 0;
    for (let i = 0; i < px.length; i += 4) {
      const d = Math.abs(px[i] - bg.r * 255) + Math.abs(px[i + 1] - bg.g * 255) + Math.abs(px[i + 2] - bg.b * 255);
      if (d > 40) hit++;
    }
    return hit / (px.length / 4);
  }

  // Canvas-relative pixels of a world point (the test hook adds the canvas offset).
  project(v) {
    const q = v.clone().project(this.camera);
    const r = this.renderer.domElement.getBoundingClientRect();
    return [r.left + (q.x + 1) / 2 * r.width, r.top + (1 - q.y) / 2 * r.height];
  }

  // The mesh under a client position: {point (world), mesh path} or null.
  pickSurface(x, y) {
    const r = this.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2((x - r.left) / r.width * 2 - 1, -((y - r.top) / r.height) * 2 + 1);
    const ray = new THREE.Raycaster();
    ray.setFromCamera(ndc, this.camera);
    const hit = ray.intersectObjects([...this.meshes.values()], false)[0];
    return hit ? { point: hit.point, mesh: hit.object.userData.path } : null;
  }

  // The knot nearest a client position within `radius` pixels.
  pickKnot(x, y, radius = 10) {
    let best = null, bestD = radius;
    for (const k of this.knots) {
      const [px, py] = this.project(k.world);
      const d = Math.hypot(px - x, py - y);
      if (d < bestD) { best = k; bestD = d; }
    }
    return best;
  }

  // The spline whose curve passes nearest a client position within `radius` pixels, with the
  // world point of the nearest sample.
  pickSpline(x, y, radius = 8) {
    let best = null, bestD = radius;
    for (const s of this.splines) {
      for (const q of s.pts) {
        const [px, py] = this.project(q);
        const d = Math.hypot(px - x, py - y);
        if (d < bestD) { best = { net: s.net, index: s.index, point: q }; bestD = d; }
      }
    }
    return best;
  }

  // Frames the given world points (or every mesh) in view.
  frame(points) {
    const box = new THREE.Box3();
    if (points?.length) points.forEach((p) => box.expandByPoint(p));
    else for (const m of this.meshes.values()) box.expandByObject(m);
    if (box.isEmpty()) return;
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const r = Math.max(sphere.radius, 0.05);
    const dir = this.camera.position.clone().sub(this.controls.target).normalize();
    if (dir.lengthSq() === 0) dir.set(0.3, 0.4, 1).normalize();
    this.controls.target.copy(sphere.center);
    this.camera.position.copy(sphere.center).addScaledVector(dir, r / Math.sin(THREE.MathUtils.degToRad(this.camera.fov / 2)) * 1.1);
    this.camera.near = r / 100; this.camera.far = r * 100;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.render();
  }
}
