// The Model Validity Manager (SERVE.md): the model in a WebGL view, the
// feature tree with editable parameters, the violations with their hints,
// undo / redo, and the class editor. Talks only to the server's /api.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const $ = (sel, root = document) => root.querySelector(sel);
const el = (tag, attrs = {}, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
};
const fmt = (x) => (Math.abs(x) >= 1e4 || (Math.abs(x) < 1e-3 && x !== 0) ? x.toExponential(3) : +x.toFixed(4)).toString();

// The bearer token, when the page was opened as /?token=T (servers started with --token).
const token = new URLSearchParams(location.search).get('token');

async function api(method, path, body) {
  const headers = {};
  if (token) headers.Authorization = `Bearer ${token}`;
  // Every POST says it is JSON: the server refuses POSTs that a page of
  // another site could send without asking (cross-site request forgery).
  if (method !== 'GET') headers['Content-Type'] = 'application/json';
  const r = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const isJson = (r.headers.get('content-type') || '').includes('json');
  const data = isJson ? await r.json() : await r.arrayBuffer();
  return { status: r.status, ok: r.ok, data };
}

const state = {
  model: null,        // GET /api/model
  check: null,        // GET /api/check
  attempt: null,      // the last refused edit: {label, report, values: {feature.param: tried}}
  selected: null,     // feature id
  showVoids: false, // the part as made first; the voids' volumes on the toggle
  sceneRevision: -1,
  ownerColours: new Map(), // owners joined by '+' -> '#rrggbb'
  partLists: new Set(), // the lists seen on the part (the others only on voids' volumes)
};

// ---------------------------------------------------------------- 3D view
const canvas = $('#view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, alpha: true, preserveDrawingBuffer: true });
renderer.setClearColor(0x000000, 0); // the page's backdrop shows through
renderer.setPixelRatio(window.devicePixelRatio || 1);
const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(40, 1, 0.1, 1e6);
camera.up.set(0, 0, 1); // model coordinates: z up
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = true;
scene.add(new THREE.HemisphereLight(0xffffff, 0x30343c, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
scene.add(sun);
let modelRoot = null;
const meshesByFeature = new Map();

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (w === 0 || h === 0) return;
  if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) || canvas.height !== Math.floor(h * renderer.getPixelRatio())) {
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
}
// Drawn on demand (a change of view, scene or highlight), not every frame:
// an idle page costs nothing, and on a software-rendered canvas the server
// keeps the CPU.
let needsRender = true;
const requestRender = () => {
  if (!needsRender) requestAnimationFrame(frame);
  needsRender = true;
};
function frame() {
  resize();
  const moving = controls.update(); // true while damping carries the view on
  sun.position.copy(camera.position).add(new THREE.Vector3(0.3, 0.2, 0.6).multiplyScalar(camera.position.length() * 0.2));
  renderer.render(scene, camera);
  needsRender = false;
  if (moving) requestRender();
}
requestAnimationFrame(frame);
controls.addEventListener('change', requestRender);
new ResizeObserver(requestRender).observe(canvas);

function fitView() {
  if (!modelRoot) return;
  const box = new THREE.Box3().setFromObject(modelRoot);
  if (box.isEmpty()) return;
  resize(); // the aspect of the canvas as laid out now
  const c = box.getCenter(new THREE.Vector3()), r = box.getSize(new THREE.Vector3()).length() / 2;
  // The bounding sphere inside the narrower of the two fields of view: a
  // viewport taller than wide (the page's middle column) sees less across.
  const half = (camera.fov * Math.PI) / 360;
  const across = Math.atan(Math.tan(half) * camera.aspect);
  const d = r / Math.sin(Math.min(half, across));
  camera.position.copy(c).add(new THREE.Vector3(0.9, -1.1, 0.8).normalize().multiplyScalar(d * 1.05));
  camera.near = d / 100; camera.far = d * 20; camera.updateProjectionMatrix();
  controls.target.copy(c);
  controls.update();
  requestRender();
}

async function loadScene(revision) {
  const r = await api('GET', '/api/scene.glb');
  if (!r.ok) { toast(r.data.error || 'no scene', true); return; }
  const gltf = await new GLTFLoader().parseAsync(r.data, '');
  const first = modelRoot === null;
  if (modelRoot) scene.remove(modelRoot);
  modelRoot = gltf.scene;
  meshesByFeature.clear();
  modelRoot.traverse((o) => {
    if (!o.isMesh) return;
    const f = (o.userData && o.userData.feature) || (o.parent && o.parent.userData.feature);
    // A feature's faces on the part (material "part": a hole's walls
    // included), and a void's whole volume (material "void").
    o.userData.isVoid = o.material.name === 'void';
    o.material = o.material.clone();
    o.material.flatShading = true;
    o.userData.baseEmissive = o.material.emissive.clone();
    if (o.userData.isVoid) {
      // Voids (holes, pockets) drawn as ghosts over the material, so that
      // one inside a boss is seen where it is.
      o.material.depthWrite = false;
      o.material.depthTest = false;
      o.material.opacity = 0.45;
      o.renderOrder = 10;
    }
    if (f) {
      o.userData.feature = f;
      if (!meshesByFeature.has(f)) meshesByFeature.set(f, []);
      meshesByFeature.get(f).push(o);
    }
  });
  scene.add(modelRoot);
  state.ownerColours.clear();
  state.partLists.clear();
  for (const l of gltf.scene.userData?.owner_lists || []) {
    state.ownerColours.set(l.owners.join('+'), l.colour);
    if (l.on_part !== false) state.partLists.add(l.owners.join('+'));
  }
  state.sceneRevision = revision;
  document.body.dataset.sceneRevision = revision;
  if (first) fitView();
  paintScene();
  renderLegend();
  renderTree();
}

function violatedFeatures() {
  const s = new Set();
  for (const v of currentViolations()) if (v.feature) s.add(v.feature);
  return s;
}
function paintScene() {
  const bad = violatedFeatures();
  let voids = 0, shownVoids = 0;
  for (const [f, list] of meshesByFeature)
    for (const m of list) {
      m.visible = !m.userData.isVoid || state.showVoids;
      if (m.userData.isVoid) voids += 1, (shownVoids += m.visible ? 1 : 0);
      m.material.emissive.copy(m.userData.baseEmissive);
      if (bad.has(f)) m.material.emissive.setRGB(0.75, 0.05, 0.05);
      if (f === state.selected) m.material.emissive.setRGB(0.05, 0.25, 0.6);
    }
  document.body.dataset.voids = `${shownVoids}/${voids}`; // voids drawn / voids in the scene
  requestRender();
}

// Click a face: select its feature.
let down = null;
canvas.addEventListener('pointerdown', (e) => (down = [e.clientX, e.clientY]));
canvas.addEventListener('pointerup', (e) => {
  if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4 || !modelRoot) return;
  const rect = canvas.getBoundingClientRect();
  const p = new THREE.Vector2(((e.clientX - rect.left) / rect.width) * 2 - 1, -((e.clientY - rect.top) / rect.height) * 2 + 1);
  const ray = new THREE.Raycaster();
  ray.setFromCamera(p, camera);
  const hit = ray.intersectObjects([...meshesByFeature.values()].flat().filter((m) => m.visible), false)[0];
  select(hit ? hit.object.userData.feature : null, true);
});

function renderLegend() {
  const box = $('#legend');
  box.replaceChildren();
  // The lists drawn: those on the part, and those on voids' volumes while the voids are.
  const drawn = [...state.ownerColours.entries()].filter(([owners]) => state.showVoids || state.partLists.has(owners));
  const entries = drawn.slice(0, 24);
  for (const [owners, colour] of entries)
    box.append(el('div', {}, el('span', { class: 'swatch', style: `background:${colour}` }),
      owners ? owners.split('+').join(' + ') : 'no cell (thinner than a voxel)'));
  if (drawn.length > entries.length) box.append(el('div', { text: `… ${drawn.length - entries.length} more owner lists` }));
  box.dataset.lists = String(drawn.length);
  box.hidden = entries.length === 0;
}

// ---------------------------------------------------------------- feature tree
function select(id, scroll) {
  state.selected = id;
  for (const li of document.querySelectorAll('.feature')) li.classList.toggle('selected', li.dataset.featureId === id);
  if (id && scroll) {
    const li = document.querySelector(`.feature[data-feature-id="${CSS.escape(id)}"]`);
    if (li) li.classList.add('open'), li.scrollIntoView({ block: 'nearest' });
  }
  paintScene();
}

let treeRendered = false;
let treeShape = ''; // the features, classes and parameter names the tree was built for
function renderTree() {
  if (!state.model) return;
  const ul = $('#feature-tree');
  const shape = JSON.stringify([$('#filter').value, state.model.features.map((f) => [f.id, f.class, f.parameters.map((p) => p.name)])]);
  if (treeRendered && shape === treeShape) {
    // Same features: update values and marks in place (a rebuild of a large tree costs more than the edit).
    const bad = violatedFeatures();
    const byId = new Map(state.model.features.map((f) => [f.id, f]));
    for (const li of ul.children) {
      const f = byId.get(li.dataset.featureId);
      li.classList.toggle('violated', bad.has(f.id));
      li.classList.toggle('selected', f.id === state.selected);
      li.querySelector('.swatch').style.background = state.ownerColours.get(f.id) || '#666';
      for (const p of f.parameters) {
        const input = li.querySelector(`input[data-param="${CSS.escape(p.name)}"]`);
        if (Number(input.dataset.committed) !== p.value || Number(input.value) !== p.value) {
          input.value = p.value;
          input.dataset.committed = p.value;
        }
        input.classList.remove('refused');
      }
    }
    return;
  }
  treeShape = shape;
  const open = new Set([...ul.querySelectorAll('.feature.open')].map((li) => li.dataset.featureId));
  const focused = document.activeElement && document.activeElement.dataset ? document.activeElement.dataset : null;
  const refocus = focused && focused.feature ? [focused.feature, focused.param] : null;
  const filter = $('#filter').value.trim().toLowerCase();
  const bad = violatedFeatures();
  ul.replaceChildren();
  for (const f of state.model.features) {
    if (filter && !f.id.toLowerCase().includes(filter) && !f.class.toLowerCase().includes(filter)) continue;
    const params = el('div', { class: 'params' });
    for (const p of f.parameters) {
      const input = el('input', {
        type: 'number', step: 'any', value: p.value, 'data-feature': f.id, 'data-param': p.name,
        min: p.range ? p.range[0] : undefined, max: p.range ? p.range[1] : undefined, 'aria-label': `${f.id}.${p.name}`,
      });
      input.dataset.committed = p.value;
      // `change` fires on Enter and on leaving a changed field.
      input.addEventListener('change', () => submitParameter(f.id, p.name, input));
      params.append(el('label', { text: p.name }), input);
      if (p.range) params.append(el('span', { class: 'range', text: `range ${fmt(p.range[0])} – ${fmt(p.range[1])}` }));
    }
    const colour = state.ownerColours.get(f.id) || '#666';
    const li = el('li', { class: 'feature', 'data-feature-id': f.id },
      el('div', { class: 'head', onclick: () => { li.classList.toggle('open'); select(f.id, false); } },
        el('span', { class: 'swatch', style: `background:${colour}` }),
        el('span', { class: 'id', text: f.id }),
        el('span', { class: 'nature', text: f.nature === 'subtractive' ? '−' : '+' }),
        el('span', { class: 'cls', text: f.class })),
      params);
    // Small models open every feature; on large ones a click (or a pick in the view) opens it.
    if (open.has(f.id) || f.id === state.selected || (!treeRendered && state.model.features.length <= 20)) li.classList.add('open');
    if (bad.has(f.id)) li.classList.add('violated');
    if (f.id === state.selected) li.classList.add('selected');
    ul.append(li);
  }
  treeRendered = true;
  $('#feature-count').textContent = state.model.features.length;
  if (refocus) {
    const again = document.querySelector(`input[data-feature="${CSS.escape(refocus[0])}"][data-param="${CSS.escape(refocus[1])}"]`);
    if (again) again.focus();
  }
}
$('#filter').addEventListener('input', renderTree);

// ---------------------------------------------------------------- edits
let busy = Promise.resolve();
const timing = {}; // of the last edit: ops request, state fetch, page update (ms)
let editStartedAt = null; // performance.now() of the parameter edit in flight
function serial(fn) { // one request at a time from this page, in order
  busy = busy.then(fn, fn);
  return busy;
}

function submitParameter(feature, param, input) {
  const value = Number(input.value);
  if (input.value === '' || !Number.isFinite(value)) { input.value = input.dataset.committed; return; }
  if (value === Number(input.dataset.committed)) return;
  const t0 = performance.now();
  editStartedAt = t0;
  return serial(async () => {
    const label = `${feature}.${param} ${fmt(Number(input.dataset.committed))} → ${fmt(value)}`;
    const ok = await applyOps([{ op: 'modify', feature, params: { [param]: value } }], label, { [`${feature}.${param}`]: value });
    if (!ok) input.classList.add('refused');
    document.body.dataset.lastEditMs = (performance.now() - t0).toFixed(1);
  });
}

// Applies operations; true when all committed. A refusal keeps the model as
// it was and shows the refused edit's violations with their hints.
async function applyOps(ops, label, tried = {}) {
  const t = performance.now();
  // Busy while the server checks: the edit's label and a Cancel button
  // (the server answers reads meanwhile, and refuses a second edit).
  $('#busy-label').textContent = label;
  $('#busy').hidden = false;
  document.body.dataset.busy = '1';
  let r;
  try {
    r = await api('POST', '/api/ops', ops);
  } finally {
    $('#busy').hidden = true;
    delete document.body.dataset.busy;
  }
  timing.ops = performance.now() - t;
  if (!r.ok) { toast(r.data.error || `HTTP ${r.status}`, true); await refresh(); return false; }
  if (r.data.valid) $('#toast').hidden = true; // no "Refused…" left over from before the fix
  const committedAll = r.data.valid && r.data.committed === ops.length;
  state.attempt = committedAll ? null : { label, report: r.data, tried };
  // What the answer already says needs no second request: a refused edit
  // left the model (and its check) as they were; a clean commit from a
  // valid model is valid.
  const known = (!r.data.valid && r.data.committed === 0 && !r.data.results.some((x) => x.status === 'committed_invalid')) ||
    (committedAll && state.check && state.check.valid);
  await refresh({ check: !known });
  if (!committedAll) toast(`Refused: ${label} — the model stays at revision ${r.data.revision}`, true);
  return committedAll;
}

async function stepHistory(action) {
  return serial(async () => {
    const r = await api('POST', `/api/${action}`);
    if (!r.ok) toast(r.data.error, true);
    state.attempt = null;
    await refresh();
  });
}

// ---------------------------------------------------------------- violations
function currentViolations() {
  if (state.attempt) return state.attempt.report.violations || [];
  return (state.check && state.check.violations) || [];
}

function instanceOf(id) {
  return (state.model.document.features || []).find((f) => f.id === id);
}

// What a hint does, as a label and the operations that apply it.
function hintAction(h) {
  if (h.action === 'set_parameter' && h.interval) {
    const [lo, hi] = h.interval;
    const key = `${h.feature}.${h.parameter}`;
    const current = state.model.features.find((f) => f.id === h.feature)?.parameters.find((p) => p.name === h.parameter)?.value;
    const wanted = state.attempt && key in state.attempt.tried ? state.attempt.tried[key] : current;
    const v = Math.min(hi, Math.max(lo, wanted)); // the nearest valid value to what was asked for
    return { label: `Set ${key} = ${fmt(v)}`, title: `valid within [${fmt(lo)}, ${fmt(hi)}]`,
      ops: [{ op: 'modify', feature: h.feature, params: { [h.parameter]: v } }], tried: { [key]: v } };
  }
  if (h.action === 'within_range' && h.interval) {
    // The declared range: its end is allowed, not known valid (it is checked when tried).
    const [lo, hi] = h.interval;
    const key = `${h.feature}.${h.parameter}`;
    const wanted = state.attempt && key in state.attempt.tried ? state.attempt.tried[key] : lo;
    const v = Math.min(hi, Math.max(lo, wanted));
    return { label: `Try ${key} = ${fmt(v)}`, title: `its range is [${fmt(lo)}, ${fmt(hi)}]; checked when tried`,
      ops: [{ op: 'modify', feature: h.feature, params: { [h.parameter]: v } }], tried: { [key]: v } };
  }
  if (h.action === 'set_together' && h.interval) {
    // A model relation ties the parameter to the one tried: both in one group.
    const key = `${h.feature}.${h.parameter}`;
    const v = h.interval[0];
    const tried = { ...(state.attempt?.tried || {}), [key]: v };
    const byFeature = {};
    for (const [k, x] of Object.entries(tried)) {
      const [fid, p] = k.split('.');
      (byFeature[fid] ||= {})[p] = x;
    }
    return { label: `Set ${key} = ${fmt(v)} with it`, title: 'a model relation ties them: applied as one group',
      ops: [{ op: 'group', ops: Object.entries(byFeature).map(([feature, params]) => ({ op: 'modify', feature, params })) }], tried };
  }
  if (h.action === 'replace_class') {
    const f = instanceOf(h.feature);
    if (!f) return null;
    const added = { ...f, class: h.class };
    const tried = {};
    for (const [k, v] of Object.entries(state.attempt?.tried || {})) {
      const [fid, p] = k.split('.');
      if (fid === h.feature) added.params = { ...(added.params || {}), [p]: v }, (tried[k] = v);
    }
    return { label: `Make ${h.feature} a ${h.class}`, ops: [{ op: 'remove', feature: h.feature }, { op: 'add', feature: added }], tried };
  }
  if (h.action === 'remove_feature')
    return { label: `Remove ${h.feature}`, ops: [{ op: 'remove', feature: h.feature }] };
  if (h.action === 'remove_dependents' && h.features)
    return { label: `Remove ${h.features.join(', ')}`, ops: h.features.map((f) => ({ op: 'remove', feature: f })) };
  return null;
}

function renderViolations() {
  const list = $('#violations');
  list.replaceChildren();
  const vs = currentViolations();
  const attempt = $('#attempt');
  attempt.hidden = !state.attempt;
  if (state.attempt)
    attempt.textContent = `Refused edit: ${state.attempt.label}. The model is unchanged; a hint below applies a fix.`;
  vs.forEach((v, i) => {
    const hints = el('div', { class: 'hints' });
    for (const h of v.hints || []) {
      const a = hintAction(h);
      if (!a) continue;
      hints.append(el('button', {
        'data-hint': h.action, 'data-hint-feature': h.feature, title: a.title,
        onclick: (e) => { e.stopPropagation(); serial(() => applyOps(a.ops, a.label, a.tried)); },
      }, a.label));
    }
    list.append(el('li', {
      class: 'violation', 'data-violation': i, 'data-kind': v.kind, 'data-feature': v.feature || '',
      onclick: () => v.feature && select(v.feature, true),
    },
      el('div', {}, el('span', { class: 'kind', text: v.kind.replace(/_/g, ' ') }),
        el('span', { class: 'where', text: [v.feature, v.class && `(${v.class})`, v.confirmed && `· ${v.confirmed}`].filter(Boolean).join(' ') })),
      el('div', { class: 'message', text: v.message }),
      hints));
  });
  $('#violation-count').textContent = vs.length;
  $('#all-valid').hidden = vs.length > 0 || !state.check;
  const pill = $('#validity');
  const valid = state.check && state.check.valid;
  pill.dataset.state = valid ? 'valid' : 'invalid';
  pill.textContent = valid ? 'valid' : `${(state.check?.violations || []).length} violation(s)`;
}

// Contacts and clearances (GET /api/cells?gap=G, as `cells --gap G`): most
// severe first, each row selecting its first feature.
async function checkGaps() {
  const gap = $('#gap').value.trim();
  const summary = $('#gap-summary');
  const list = $('#gaps');
  list.replaceChildren();
  summary.hidden = false;
  summary.textContent = 'checking clearances…';
  const r = await api('GET', `/api/cells?gap=${encodeURIComponent(gap)}`);
  if (!r.ok) { summary.textContent = r.data.error; toast(r.data.error, true); return; }
  const units = state.model?.document?.units || 'mm';
  const n = (x, d) => Number(x).toPrecision(d);
  for (const c of r.data.contacts) {
    list.append(el('li', { class: 'gap contact', 'data-gap': 'contact', 'data-features': c.features.join(' '),
      onclick: () => select(c.features[0], true) },
      el('div', {}, el('span', { class: 'kind', text: 'contact' }), el('span', { class: 'where', text: c.features.join(' & ') })),
      el('div', { class: 'message', text: c.area > 0
        ? `${n(c.area, 6)} ± ${n(c.area_bound, 2)} ${units}² of ${c.faces.join(', ')}`
        : `touching along a line or at points (${c.faces.join(', ')})` })));
  }
  for (const c of r.data.clearances) {
    list.append(el('li', { class: 'gap clearance', 'data-gap': 'clearance', 'data-features': c.features.join(' '),
      onclick: () => select(c.features[0], true) },
      el('div', {}, el('span', { class: 'kind', text: 'clearance' }), el('span', { class: 'where', text: c.features.join(' & ') })),
      el('div', { class: 'message', text: `${n(c.distance, 7)} ${units} (−${n(c.distance_bound, 2)}) between ${c.faces.join(' and ')}` })));
  }
  summary.textContent = `${r.data.contacts.length} contact(s), ${r.data.clearances.length} pair(s) closer than ${gap} ${units} (revision ${r.data.revision})`;
  document.body.dataset.gapsRevision = r.data.revision;
}

// ---------------------------------------------------------------- state
async function refresh({ check = true } = {}) {
  const t = performance.now();
  const [m, c] = await Promise.all([api('GET', '/api/model'), check ? api('GET', '/api/check') : null]);
  timing.fetch = performance.now() - t;
  if (!m.ok) { toast(m.data.error, true); return; }
  state.model = m.data;
  if (c) state.check = c.ok ? c.data : null;
  else if (state.check) state.check = { ...state.check, revision: m.data.revision };
  const rev = $('#revision');
  rev.textContent = m.data.revision;
  rev.dataset.revision = m.data.revision;
  $('[data-action=undo]').disabled = !m.data.can_undo;
  $('[data-action=redo]').disabled = !m.data.can_redo;
  renderTree();
  renderViolations();
  paintScene();
  if (document.body.dataset.gapsRevision !== undefined && Number(document.body.dataset.gapsRevision) !== m.data.revision) {
    $('#gaps').replaceChildren(); // of an older revision: stale
    $('#gap-summary').textContent = 'The model changed: check the clearance again.';
    delete document.body.dataset.gapsRevision;
  }
  timing.render = performance.now() - t - timing.fetch;
  document.body.dataset.timing = JSON.stringify(timing);
  if (editStartedAt !== null) { // the figure docs/benchmarks.md records: edit to updated violations
    document.body.dataset.lastEditViolationsMs = (performance.now() - editStartedAt).toFixed(1);
    editStartedAt = null;
  }
  if (m.data.solvable && state.sceneRevision !== m.data.revision) await loadScene(m.data.revision);
  document.body.dataset.revision = m.data.revision;
  if (!$('#class-view').hidden || !classListRendered) renderClassList();
}

let toastTimer = 0;
function toast(text, bad = false) {
  const t = $('#toast');
  t.textContent = text;
  t.classList.toggle('bad', bad);
  t.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => (t.hidden = true), 4000);
}

$('[data-action=cancel]').addEventListener('click', () => api('POST', '/api/cancel'));
$('[data-action=undo]').addEventListener('click', () => stepHistory('undo'));
$('[data-action=redo]').addEventListener('click', () => stepHistory('redo'));
$('[data-action=fit]').addEventListener('click', fitView);
$('#gap-form').addEventListener('submit', (e) => { e.preventDefault(); serial(checkGaps); });
$('[data-action=toggle-voids]').addEventListener('click', () => { state.showVoids = !state.showVoids; paintScene(); renderLegend(); });
$('[data-action=save]').addEventListener('click', async () => {
  const r = await api('POST', '/api/save');
  toast(r.ok ? `Saved to ${r.data.saved}` : r.data.error, !r.ok);
});
document.addEventListener('keydown', (e) => {
  if (!(e.ctrlKey || e.metaKey) || e.key.toLowerCase() !== 'z' || e.target.tagName === 'INPUT') return;
  e.preventDefault();
  stepHistory(e.shiftKey ? 'redo' : 'undo');
});
for (const b of document.querySelectorAll('.tab'))
  b.addEventListener('click', () => {
    for (const o of document.querySelectorAll('.tab')) o.classList.toggle('active', o === b);
    $('#model-view').hidden = b.dataset.tab !== 'model';
    $('#class-view').hidden = b.dataset.tab !== 'classes';
    if (b.dataset.tab === 'classes') renderClassList();
  });

// ---------------------------------------------------------------- class editor
const BOUNDARY_KINDS = ['on_boundary', 'partly_on_boundary', 'not_on_boundary', 'partly_not_on_boundary'];
const INTERACTIONS = ['splitting', 'disconnection', 'boundary_clearance', 'volume_clearance', 'closure', 'absorption',
  'geometric', 'transmutation', 'topologic'];
let classListRendered = false;
let editing = null; // {name, draft}

function renderClassList() {
  if (!state.model) return;
  classListRendered = true;
  const ul = $('#class-list');
  ul.replaceChildren();
  for (const name of Object.keys(state.model.classes).sort()) {
    const c = state.model.classes[name];
    ul.append(el('li', { class: 'feature' + (editing && editing.name === name ? ' selected' : ''), 'data-class': name },
      el('div', { class: 'head', onclick: () => editClass(name) },
        el('span', { class: 'id', text: name }),
        el('span', { class: 'nature', text: c.nature === 'subtractive' ? '−' : '+' }))));
  }
}

function editClass(name) {
  editing = { name, draft: structuredClone(state.model.classes[name]) };
  renderClassList();
  const d = editing.draft;
  const box = $('#class-editor');
  box.replaceChildren(el('h2', { text: `${name} · ${d.nature || 'additive'}` }));

  const params = el('table', {}, el('tr', {}, el('th', { text: 'parameter' }), el('th', { text: 'default' }),
    el('th', { text: 'min' }), el('th', { text: 'max' })));
  for (const [p, def] of Object.entries(d.parameters || {})) {
    const num = (value, set, attr) => {
      const i = el('input', { type: 'number', step: 'any', value: value ?? '', 'data-class-param': p, 'data-field': attr });
      i.addEventListener('change', () => set(i.value === '' ? null : Number(i.value)));
      return el('td', {}, i);
    };
    const spec = typeof def === 'number' ? { default: def } : def;
    d.parameters[p] = spec;
    params.append(el('tr', {}, el('td', { text: p }),
      num(spec.default, (v) => (spec.default = v), 'default'),
      num(spec.range?.[0], (v) => { spec.range = [v, spec.range?.[1] ?? v]; }, 'min'),
      num(spec.range?.[1], (v) => { spec.range = [spec.range?.[0] ?? v, v]; }, 'max')));
  }
  box.append(el('h3', { text: 'Parameters and ranges' }), params);
  if (d.algebraic?.length) box.append(el('p', { class: 'hint-text', text: `relations: ${d.algebraic.join(';  ')}` }));

  d.validity = d.validity || {};
  const boundary = el('table', {});
  for (const face of Object.keys(d.faces || {})) {
    const s = el('select', { 'data-class-face': face },
      el('option', { value: '', text: '(no constraint)' }), ...BOUNDARY_KINDS.map((k) => el('option', { value: k, text: k.replace(/_/g, ' ') })));
    s.value = (d.validity.boundary || {})[face] || '';
    s.addEventListener('change', () => {
      d.validity.boundary = d.validity.boundary || {};
      if (s.value) d.validity.boundary[face] = s.value; else delete d.validity.boundary[face];
    });
    boundary.append(el('tr', {}, el('td', { text: face }), el('td', {}, s)));
  }
  box.append(el('h3', { text: 'Boundary constraints' }), boundary);

  const forbid = el('div', { class: 'forbid' });
  for (const k of INTERACTIONS) {
    const cb = el('input', { type: 'checkbox', 'data-class-forbid': k });
    cb.checked = (d.validity.forbid || []).includes(k);
    cb.addEventListener('change', () => {
      const set = new Set(d.validity.forbid || []);
      cb.checked ? set.add(k) : set.delete(k);
      d.validity.forbid = INTERACTIONS.filter((x) => set.has(x));
    });
    forbid.append(el('label', {}, cb, ` ${k.replace(/_/g, ' ')}`));
  }
  box.append(el('h3', { text: 'Forbidden interactions' }), forbid);

  const samples = el('input', { type: 'number', value: 64, min: 1, max: 4096, style: 'width:90px', 'data-field': 'samples' });
  const out = el('div', { id: 'validation' });
  const run = el('button', { 'data-action': 'validate-class' }, 'Validate');
  run.addEventListener('click', async () => {
    run.disabled = true;
    out.replaceChildren(el('p', { class: 'hint-text', text: `validating ${samples.value} samples…` }));
    const r = await api('POST', '/api/validate-class', { class: name, samples: Number(samples.value), definition: d });
    run.disabled = false;
    out.replaceChildren();
    if (!r.ok) { out.append(el('p', { class: 'error', text: r.data.error })); return; }
    showValidation(out, r.data);
  });
  box.append(el('h3', { text: 'Class validation' }), el('div', {}, 'samples ', samples, ' ', run), out);
}

function showValidation(out, v) {
  out.append(el('p', { class: 'summary', 'data-validation': v.class },
    `${v.valid} of ${v.samples} samples valid` +
    (Object.keys(v.failures).length ? ' — ' + Object.entries(v.failures).map(([k, n]) => `${k}: ${n}`).join(', ') : '')));
  for (const r of v.regions || [])
    out.append(el('p', { class: 'hint-text', text: `${r.kind} where ${r.parameter} ${r.where} ${fmt(r.threshold)} (${r.failing_inside} of ${r.failing_total} failing samples): restrict the range or relax the class` }));
  const plots = el('div', { class: 'plots' });
  for (const h of v.histograms || []) plots.append(failurePlot(h));
  out.append(plots);
}

// The failure rate over one parameter, one bar per bin.
function failurePlot(h) {
  const W = 260, H = 130, L = 30, B = 22, n = h.samples.length;
  const ns = 'http://www.w3.org/2000/svg';
  const svg = document.createElementNS(ns, 'svg');
  svg.setAttribute('width', W); svg.setAttribute('height', H);
  const add = (tag, attrs, text) => {
    const e = document.createElementNS(ns, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    svg.append(e);
    return e;
  };
  add('line', { x1: L, y1: H - B, x2: W - 4, y2: H - B, stroke: '#555' });
  add('line', { x1: L, y1: 6, x2: L, y2: H - B, stroke: '#555' });
  add('text', { x: 2, y: 12 }, '100%');
  add('text', { x: 10, y: H - B }, '0%');
  const bw = (W - L - 8) / n;
  for (let i = 0; i < n; ++i) {
    const rate = h.samples[i] ? h.failures[i] / h.samples[i] : 0;
    const bh = rate * (H - B - 8);
    const r = add('rect', { x: L + 2 + i * bw, y: H - B - bh, width: bw - 2, height: bh, fill: rate > 0 ? '#ff5d5d' : '#3fbf7f' });
    r.append(Object.assign(document.createElementNS(ns, 'title'), { textContent: `${h.failures[i]} of ${h.samples[i]} samples fail` }));
    if (h.samples[i] && rate === 0) add('rect', { x: L + 2 + i * bw, y: H - B - 2, width: bw - 2, height: 2, fill: '#3fbf7f' });
  }
  add('text', { x: L, y: H - 6 }, fmt(h.range[0]));
  add('text', { x: W - 40, y: H - 6 }, fmt(h.range[1]));
  return el('div', { class: 'plot', 'data-plot': h.parameter }, el('div', { text: `failure rate over ${h.parameter}` }), svg);
}

refresh().catch((e) => toast(String(e), true));
