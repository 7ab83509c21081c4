// Names a rigger would otherwise have to type exactly.
//
// The bind panel's joint search asks the server (`GET /api/joints`), which searches and resolves
// with the library's rules, the ones the CLI's `--joint` and Python's `bind` use: a joint's own
// name or any unique suffix of its path (whole components) finds its full path, and an ambiguous
// one is refused with its candidates. The list shows full paths (the joint's own name in bold);
// Bind sends the full path the typed name resolves to.
//
// The create panel proposes, for the chosen mesh, a free `Curvenet<N>` under its SkelRoot and the
// rest pose (`preceding` on a skinned mesh), from `GET /api/new-curvenet`, again when the mesh
// changes and after a create. What the rigger typed or chose instead stays.
import { api } from './api.js';

const $ = (id) => document.getElementById(id);

export function createJointSearch(activeNet) {
  const input = $('joint');
  const list = $('joint-matches');
  const note = $('joint-note');
  let asked = 0;

  const lookup = () => {
    const net = activeNet();
    return net ? api.joints(net, input.value) : Promise.resolve(null);
  };

  function show(r) {
    list.innerHTML = '';
    note.textContent = '';
    if (!r) return;
    for (const path of r.matches) {
      const li = document.createElement('li');
      const cut = path.lastIndexOf('/') + 1;
      const leaf = document.createElement('b');
      leaf.textContent = path.slice(cut);
      li.append(path.slice(0, cut), leaf);
      li.dataset.joint = path;
      li.title = path;
      // Before the input loses focus (which hides the list).
      li.onmousedown = (e) => {
        e.preventDefault();
        input.value = path;
        refresh();
      };
      list.appendChild(li);
    }
    if (r.count > r.matches.length) {
      const li = document.createElement('li');
      li.className = 'more';
      li.textContent = `… ${r.count - r.matches.length} more: type more of the name`;
      list.appendChild(li);
    }
    if (r.resolved && r.resolved !== input.value) note.textContent = `binds ${r.resolved}`;
    else if (r.error && input.value.trim()) note.textContent = r.error;
  }

  async function refresh() {
    const n = ++asked;
    let r;
    try {
      r = await lookup();
    } catch (e) {
      r = { matches: [], count: 0, error: e.message };
    }
    if (n === asked) show(r); // else a later keystroke's answer is coming
  }

  input.addEventListener('input', refresh);
  input.addEventListener('focus', () => { list.hidden = false; refresh(); });
  input.addEventListener('blur', () => { list.hidden = true; });

  return {
    refresh,
    // The full path binding the typed name takes; what was typed when it does not resolve, so
    // the server refuses it with the library's message (the candidates of an ambiguous one).
    async resolve() {
      const r = await lookup().catch(() => null);
      return r?.resolved ?? input.value;
    },
  };
}

export function createProposal() {
  const mesh = $('new-mesh');
  const path = $('new-path');
  const rest = $('new-rest-pose');
  let shown = null; // the proposal the fields hold, unless the rigger changed them

  async function propose() {
    const m = mesh.value;
    if (!m) return null;
    const p = await api.newCurvenet(m).catch(() => null);
    if (!p || mesh.value !== m) return null;
    if (!path.value || path.value === shown?.path) path.value = p.path;
    if (shown === null || rest.value === shown.restPose) rest.value = p.restPose;
    path.placeholder = p.path;
    shown = p;
    return p;
  }

  mesh.addEventListener('change', propose);
  return { propose, shown: () => shown };
}
