// The settings panel: every setting of the active curvenet as the schema declares it (the
// scene's `settings`), its value on the pending stage, and "fallback" where no layer authors it.
// A change sends one `set` operation, the one `curvenet set NAME=VALUE` makes; the server's
// answer (a refusal included) is what the page then shows.

// The text an input shows for a value, and the JSON value an input's text means.
function show(value) {
  return Array.isArray(value) ? value.join(', ') : String(value);
}

function read(decl, text) {
  if (decl.type.endsWith('[]')) {
    const items = text.split(',').map((s) => s.trim()).filter((s) => s !== '');
    return items.map((s) => (Number.isFinite(Number(s)) ? Number(s) : s));
  }
  if (decl.type === 'token') return text;
  const n = Number(text);
  return text.trim() !== '' && Number.isFinite(n) ? n : text;
}

// Whether a setting is read by the curvenet's current deformer (profile:*, wire:*).
function used(property, deformer) {
  const group = property.split(':')[1];
  return !['profile', 'wire'].includes(group) || group === deformer;
}

export function renderSettings(el, decls, net, send) {
  el.innerHTML = '';
  if (!net) {
    el.textContent = 'no curvenet';
    return;
  }
  const deformer = net.values['curvenet:deformer'];
  for (const d of decls) {
    const row = document.createElement('label');
    row.className = 'setting';
    const authored = net.authored.includes(d.property);
    if (!used(d.property, deformer)) row.classList.add('unused');
    const name = document.createElement('span');
    name.textContent = d.property.replace(/^curvenet:/, '');
    name.title = d.property;
    let input;
    if (d.allowed.length) {
      input = document.createElement('select');
      input.innerHTML = d.allowed.map((t) => `<option>${t}</option>`).join('');
    } else {
      input = document.createElement('input');
      input.type = 'text';
      input.spellcheck = false;
    }
    input.value = show(net.values[d.property]);
    input.dataset.property = d.property;
    input.title = `${d.doc}\n${d.type}${d.uniform ? ' (uniform)' : ''}; fallback: ${show(d.fallback)}`;
    const tag = document.createElement('em');
    tag.textContent = authored ? '' : 'fallback';
    if (!authored) input.classList.add('fallback');
    input.onchange = () => send({ [d.property]: read(d, input.value) });
    row.append(name, input, tag);
    el.appendChild(row);
  }
}
