// adverb studio's page. The server owns the session (motion, chain, conversation, robot); this
// page shows it and sends what the user does as `{op: …}` messages over one WebSocket. Bulk
// numbers arrive as binary frames: a u32 header length, the JSON header, padding, then f32s.

const $ = (id) => document.getElementById(id);
// Writes only what changed: an unchanged element is not laid out or painted again (without a
// GPU every repainted pixel is paid for on each drag step).
const setText = (e, text) => { if (e.textContent !== text) e.textContent = text; };
const setHidden = (e, hidden) => { if (e.hidden !== hidden) e.hidden = hidden; };
const el = (tag, props = {}, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c != null) e.append(c);
  return e;
};

// Everything the page knows, exposed for the browser tests and the latency benchmark.
const S = (window.studio = {
  ws: null, me: null, effects: [], joints: [], body: null, postures: [],
  motion: null, result: null, chain: { stages: [], selected: null, picks: [] }, picked: [],
  mood: null, t: 0, playing: false, inputSeq: 0, pending: new Map(), latencies: [], results: 0,
  errors: [], lastPlay: null, golden: new Map(), rules: null, uploadError: null, downloads: [],
  pageErrors: [], selected: new Set(), clip: null, view: null, compare: null, done: [],
  presets: null, snap: null, followed: 0,
});

// The page's own uncaught exceptions, kept for the browser tests (which fail on any) and shown
// in the status line, so a broken handler is not silently a dead control.
const pageError = (message) => {
  S.pageErrors.push(message);
  notice(`page error: ${message}`, true);
};
window.addEventListener('error', (ev) =>
  pageError(`${ev.message} (${ev.filename}:${ev.lineno}:${ev.colno})`));
window.addEventListener('unhandledrejection', (ev) => pageError(String(ev.reason)));

// ----- the connection -----

function connect() {
  const ws = new WebSocket(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`);
  ws.binaryType = 'arraybuffer';
  S.ws = ws;
  ws.onopen = () => {
    $('connection').textContent = 'connected'; $('connection').className = 'good';
    document.body.classList.remove('offline');
    setHidden($('offline'), true);
  };
  // While the studio cannot be reached every control is refused visibly (greyed, and an edit
  // says it was not sent); on reconnect the page shows what the studio has.
  ws.onclose = () => {
    $('connection').textContent = 'offline (reconnecting)'; $('connection').className = 'bad';
    document.body.classList.add('offline');
    setHidden($('offline'), false);
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    S.arrived = performance.now();
    if (typeof ev.data === 'string') handle(JSON.parse(ev.data), null);
    else {
      const buf = ev.data;
      const len = new DataView(buf).getUint32(0, true);
      const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, len)));
      const start = Math.ceil((4 + len) / 4) * 4;
      handle(head, new Float32Array(buf, start));
    }
  };
}

// The protocol (engine/studio/src/protocol.rs): every op the page sends and every message type
// it handles, listed once here; a test on the server side checks both lists against its enums.
const OPS = [
  'open', 'add', 'remove', 'move', 'bypass', 'set', 'reset', 'select', 'load-chain', 'undo',
  'redo', 'save-chain', 'export', 'bands', 'pose', 'channels', 'ack', 'play', 'stop', 'home',
  'say', 'rules-edit', 'rules-apply', 'rules-reload', 'golden', 'key', 'key-add', 'key-delete',
  'key-paste', 'key-stretch', 'key-timing', 'mirror', 'capture', 'revert', 'new-motion',
  'save-motion', 'save-posture', 'preset-save', 'preset-load', 'preset-rename', 'preset-delete',
  'compare',
];

const HANDLERS = Object.freeze({
  hello: (m) => hello(m),
  catalog: (m) => catalog(m),
  motion: (m, numbers) => motion(m, numbers),
  chain: (m) => chain(m),
  history: (m) => history(m),
  result: (m, numbers) => result(m, numbers),
  bands: (m, numbers) => bands(m, numbers),
  pose: (m, numbers) => posed(m, numbers),
  play: (m) => play(m),
  mood: (m) => mood(m),
  rules: (m) => rules(m),
  'golden-list': (m) => goldenList(m),
  'golden-result': (m, numbers) => goldenResult(m, numbers),
  download: (m) => download(m),
  error: (m) => notice(m.message, true),
  presets: (m) => presets(m),
  compare: (m, numbers) => compared(m, numbers),
  done: (m) => { S.done.push(m.message); notice(m.message); },
});

// Ops that only ask for something; anything else is an edit, refused visibly while offline.
const ASKS = new Set(['ack', 'pose', 'bands']);

function send(message) {
  if (!OPS.includes(message.op)) throw new Error(`the page sent an op the protocol lacks: ${message.op}`);
  if (S.ws && S.ws.readyState === 1) { S.ws.send(JSON.stringify(message)); return true; }
  if (!ASKS.has(message.op)) notice(`not sent (${message.op}): the studio is offline; the page shows the studio's state again when it is back`, true);
  return false;
}

// The one place messages for the user go: the header, where they are seen, until the next
// success replaces them.
function notice(text, bad = false) {
  const n = $('notice');
  setText(n, text);
  n.className = bad ? 'bad' : '';
  if (bad) S.errors.push(text);
}

function handle(m, numbers) {
  const handler = HANDLERS[m.type];
  if (!handler) throw new Error(`a message type the page does not know: ${m.type}`);
  return handler(m, numbers);
}

// A motion's signals from a frame: per channel a view of its samples, then the times.
function unpack(layout, numbers) {
  const n = layout.frames;
  const channels = new Map();
  layout.channels.forEach((name, i) => channels.set(name, numbers.subarray(i * n, (i + 1) * n)));
  const times = numbers.subarray(layout.channels.length * n, (layout.channels.length + 1) * n);
  return { names: layout.channels, channels, times, frames: n, duration: layout.duration_s,
    rest: numbers.subarray((layout.channels.length + 1) * n) };
}

// ----- hello, motions -----

function hello(m) {
  // A new connection (or the studio restarted): nothing in flight survives it.
  S.me = m.you;
  S.pending.clear();
  poseInFlight = false;
  S.effects = m.effects; S.joints = m.joints; S.body = m.body; S.postures = m.postures;
  if (m.body && m.body.scale !== view3d.scale) {
    const k = m.body.scale;
    Object.assign(view3d, { scale: k, dist: 900 * k, target: [0, 0, -40 * k], floor: null });
  }
  S.limits = { upload: m.upload_limit, line: m.line_limit };
  S.restored = m.restored;
  notice(m.restored || '');
  const uncontrolled = m.param_types.filter((type) => !CONTROLS[type]);
  if (uncontrolled.length) throw new Error(`no control for parameter types: ${uncontrolled.join(', ')}`);
  $('robot-status').textContent = `${m.robot} on ${m.port}`;
  S.port = m.port;
  const add = $('add-effect');
  add.replaceChildren(...m.effects.map((e) => el('option', { value: e.id, text: `${e.id} — ${e.name}`, title: e.description })));
  const fmt = $('upload-format');
  fmt.replaceChildren(el('option', { value: 'auto', text: 'format: auto' }),
    ...m.formats.map((f) => el('option', { value: f.name, text: f.name, title: f.summary })));
  $('export').replaceChildren('Export result:',
    ...m.formats.map((f) => el('button', { text: f.name, title: f.summary, 'data-format': f.name,
      onclick: () => send({ op: 'export', format: f.name }) })));
  $('posture-names')?.remove();
  const dl = el('datalist', { id: 'posture-names' }, ...m.postures.map((p) => el('option', { value: p })));
  document.body.append(dl);
  S.snap = m.snap_deg;
  setupView();
  poseEditor();
}

function catalog(m) {
  const list = $('motions');
  list.replaceChildren(...m.motions.map((x) => el('option', { value: x.name, text: x.name, title: x.origin })));
  if (m.current) list.value = m.current;
}

let motionsOpened = 0;

function motion(m, numbers) {
  // `opened` tells the plots' back layers that the original changed; an edit of the same
  // motion keeps the cursor, the view and the selected keys.
  const same = S.motion && S.motion.name === m.name;
  const channels = S.motion && S.motion.names.join();
  S.motion = { ...m, ...unpack(m.layout, numbers), opened: ++motionsOpened };
  if (!same) { S.selected = new Set(); S.view = null; }
  for (const k of [...S.selected]) if (k >= S.motion.frames) S.selected.delete(k);
  view3d.floor = null;
  $('upload-error').hidden = true;
  const warn = m.warnings.length ? ` · ${m.warnings.join('; ')}` : '';
  const edited = m.edited ? ' · edited' : '';
  const fixed = m.not_editable ? ` · ${m.not_editable}` : '';
  $('motion-info').textContent = `${m.name}: ${m.layout.channels.length} channels, ${m.layout.source_frames} ${m.keyframes ? 'keyframes' : `frames @ ${Number(m.rate_hz.toPrecision(6))} Hz`}, ${m.layout.duration_s.toFixed(2)} s${edited}${warn}${fixed}`;
  if (!same || channels !== S.motion.names.join()) pickers();
  if (!same) S.t = 0;
  // The studio sends a result after every motion: an edit's comes right behind it and draws
  // both (drawing here as well cost a drag step a layout and the plots twice); another
  // motion is drawn at once, its result perhaps a long chain away.
  if (!same) drawPlots();
  keyPanel();
  showPose();
}

function pickers() {
  const box = $('channels');
  box.replaceChildren(...S.motion.names.map((name) => el('label', {},
    el('input', { type: 'checkbox', value: name, ...(S.picked.includes(name) ? { checked: '' } : {}),
      onchange: (ev) => {
        const names = ev.target.checked ? [...S.picked, name] : S.picked.filter((c) => c !== name);
        names.sort((a, b) => S.motion.names.indexOf(a) - S.motion.names.indexOf(b));
        send({ op: 'channels', names });
      } }), ' ', name, el('br'))));
}

// The channels plotted are the session's, per motion (an edit like any other): every tab's
// results carry them.
S.pick = (names) => send({ op: 'channels', names });

$('motions').addEventListener('change', (ev) => send({ op: 'open', name: ev.target.value }));

// A file goes to the bench over an HTTP upload (its bytes as they are, streamed), not inside a
// WebSocket message; the answer says what the studio made of it.
async function uploadFile(file) {
  const limit = S.limits.upload;
  if (file.size > limit) {
    return uploadError({ message: `${file.name}: ${(file.size / 2 ** 20).toFixed(1)} MiB is larger than the ${limit / 2 ** 20} MiB upload limit: give the file to the studio with --motions DIR instead` });
  }
  $('upload-error').hidden = true;
  setText($('upload-status'), `uploading ${file.name}…`);
  const query = new URLSearchParams({ name: file.name, format: $('upload-format').value });
  let answer;
  try {
    const response = await fetch(`/upload?${query}`, { method: 'POST', body: file });
    answer = await response.json();
  } catch (e) {
    answer = { message: `${file.name}: not uploaded: ${e.message}` };
  }
  setText($('upload-status'), '');
  if (answer.message) uploadError(answer);
}
$('upload-button').addEventListener('click', () => $('upload').click());
$('load-chain-button').addEventListener('click', () => $('load-chain').click());
$('upload').addEventListener('change', (ev) => { if (ev.target.files[0]) uploadFile(ev.target.files[0]); ev.target.value = ''; });
document.addEventListener('dragover', (ev) => ev.preventDefault());
document.addEventListener('drop', (ev) => {
  ev.preventDefault();
  const f = ev.dataTransfer.files[0];
  if (f) (f.name.endsWith('.toml') ? loadChainFile(f) : uploadFile(f));
});

// The message names the file and its line itself (`walk.csv:2: expected …`).
function uploadError(m) {
  S.uploadError = m;
  const e = $('upload-error');
  e.hidden = false;
  e.textContent = m.message;
}

function download(m) {
  S.downloads.push(m);
  setHidden($('export-note'), !m.lost);
  setText($('export-note'), m.lost ? `${m.name}: ${m.lost}` : '');
  const a = el('a', { href: URL.createObjectURL(new Blob([m.text], { type: 'text/plain' })), download: m.name });
  document.body.append(a); a.click(); a.remove();
}

// ----- the chain editor -----

const specOf = (id) => S.effects.find((e) => e.id === id);

$('add-stage').addEventListener('click', () => send({ op: 'add', effect: $('add-effect').value }));
$('save-chain').addEventListener('click', () => send({ op: 'save-chain' }));
async function loadChainFile(f) { send({ op: 'load-chain', text: await f.text() }); }
$('load-chain').addEventListener('change', (ev) => { if (ev.target.files[0]) loadChainFile(ev.target.files[0]); ev.target.value = ''; });

function chain(m) {
  const mine = m.by != null && m.by === S.me;
  // An edit of this tab that went through clears an error the header still shows.
  if (mine && $('notice').className === 'bad') notice('');
  const old = S.chain.stages;
  const sameShape = old.length === m.stages.length && m.stages.every((st, i) => st.effect === old[i].effect);
  S.chain = m;
  if (JSON.stringify(m.picks) !== JSON.stringify(S.picked)) {
    S.picked = m.picks;
    if (S.motion) pickers();
    drawPlots();
  }
  // The controls are updated in place when the chain keeps its shape, and the one in use (a
  // drag, a number being typed) is left alone: another tab's edit never takes its focus.
  const cards = document.querySelectorAll('#stages .stage').length;
  if (sameShape && cards === m.stages.length) { if (!mine) refreshChain(old); else markSelected(); }
  else renderChain();
  requestBands();
}

function refreshChain(old) {
  document.querySelectorAll('#stages .stage').forEach((card, i) => {
    const st = S.chain.stages[i], was = old[i];
    card.classList.toggle('bypassed', st.bypass);
    card.querySelector('.bypass').checked = st.bypass;
    const spec = specOf(st.effect);
    if (!spec) return;
    for (const p of spec.params) {
      if (JSON.stringify(st.params[p.id]) === JSON.stringify(was.params[p.id])) continue;
      const wrap = card.querySelector(`.param[data-param="${CSS.escape(p.id)}"]`);
      if (wrap && !wrap.contains(document.activeElement)) wrap.replaceWith(paramControl(i, p, st.params[p.id]));
    }
  });
  markSelected();
  showStageErrors();
}

// After ↑ ↓ ✕ ↺ the chain is drawn again; focus goes back to the control that did it (on its
// stage's new card), not to the page.
let refocus = null;
function focusAfterRender() {
  if (!refocus) return;
  const { stage, role } = refocus;
  refocus = null;
  const card = document.querySelector(`#stages .stage[data-stage="${stage}"]`);
  const target = (card && (card.querySelector(`[data-role="${role}"]:not([disabled])`) || card.querySelector('.name'))) || $('add-effect');
  target.focus();
}

function markSelected() {
  document.querySelectorAll('#stages .stage').forEach((card, i) => card.classList.toggle('selected', i === S.chain.selected));
}

// A gesture is one step of the history: every input of one drag or one typed number carries
// the control's gesture number, and its `change` (the drag let go, the number committed) ends it.
let gestures = 0;
const gestureOf = new WeakMap();
function gesture(control) {
  if (!control) return ++gestures;
  if (!gestureOf.has(control)) {
    gestureOf.set(control, ++gestures);
    control.addEventListener?.('change', () => gestureOf.delete(control), { once: true });
  }
  return gestureOf.get(control);
}

function setParam(stage, param, value, control = null) {
  const seq = ++S.inputSeq;
  S.pending.set(seq, performance.now());
  performance.mark(`input-${seq}`);
  S.chain.stages[stage].params[param] = value;
  send({ op: 'set', stage, param, value, seq, gesture: gesture(control) });
}

// ----- undo and redo -----

function history(m) {
  S.history = m;
  const last = (list) => list[list.length - 1];
  $('undo').disabled = !m.undo.length;
  $('redo').disabled = !m.redo.length;
  $('undo').title = m.undo.length ? `Undo ${last(m.undo)} (Ctrl+Z)` : 'Nothing to undo';
  $('redo').title = m.redo.length ? `Redo ${last(m.redo)} (Ctrl+Shift+Z or Ctrl+Y)` : 'Nothing to redo';
  setText($('history-count'), `${m.undo.length} ↶ · ${m.redo.length} ↷`);
  $('history-list').replaceChildren(
    ...m.undo.map((label) => el('li', { text: label })),
    ...[...m.redo].reverse().map((label) => el('li', { class: 'undone', text: label })));
  if (m.did) notice(m.did);
}
$('undo').addEventListener('click', () => send({ op: 'undo' }));
$('redo').addEventListener('click', () => send({ op: 'redo' }));
// Ctrl+Z in a text field undoes its typing (the browser's own); anywhere else, the session's.
document.addEventListener('keydown', (ev) => {
  if (!(ev.ctrlKey || ev.metaKey)) return;
  const typing = ev.target.matches && ev.target.matches('textarea, input[type=text], input:not([type])');
  if (typing) return;
  const key = ev.key.toLowerCase();
  if (key === 'z' && !ev.shiftKey) { ev.preventDefault(); send({ op: 'undo' }); }
  else if ((key === 'z' && ev.shiftKey) || key === 'y') { ev.preventDefault(); send({ op: 'redo' }); }
});

function renderChain() {
  const box = $('stages');
  box.replaceChildren(...S.chain.stages.map((st, i) => stageCard(st, i)));
  markSelected();
  showStageErrors();
  focusAfterRender();
}

// A stage's action: sent, and focus kept on `role` of stage `after` once the chain is back.
function stageAction(message, after, role) {
  refocus = { stage: after, role };
  send(message);
}

function stageCard(st, i) {
  const spec = specOf(st.effect);
  const n = S.chain.stages.length;
  const name = `${i + 1}. ${st.effect}`;
  const head = el('div', { class: 'stage-head' },
    el('button', { class: 'name', text: name, title: spec ? `${spec.description} (select: its bands)` : '',
      'aria-pressed': String(S.chain.selected === i),
      onclick: () => stageAction({ op: 'select', stage: S.chain.selected === i ? null : i }, i, 'name') }),
    el('label', { title: 'Bypass: leave this stage out of the run' },
      el('input', { type: 'checkbox', class: 'bypass', 'aria-label': `bypass ${name}`, ...(st.bypass ? { checked: '' } : {}),
        onchange: (ev) => send({ op: 'bypass', stage: i, bypass: ev.target.checked }) }), 'bypass'),
    el('button', { text: '↑', title: 'Move up', 'aria-label': `move ${name} up`, 'data-role': 'up', ...(i === 0 ? { disabled: '' } : {}),
      onclick: () => stageAction({ op: 'move', stage: i, to: i - 1 }, i - 1, 'up') }),
    el('button', { text: '↓', title: 'Move down', 'aria-label': `move ${name} down`, 'data-role': 'down', ...(i === n - 1 ? { disabled: '' } : {}),
      onclick: () => stageAction({ op: 'move', stage: i, to: i + 1 }, i + 1, 'down') }),
    el('button', { text: '↺', title: 'Every parameter back to its default', 'aria-label': `reset ${name}`, 'data-role': 'reset',
      onclick: () => stageAction({ op: 'reset', stage: i }, i, 'reset') }),
    el('button', { text: '✕', title: 'Remove the stage', 'aria-label': `remove ${name}`, class: 'remove', 'data-role': 'remove',
      onclick: () => stageAction({ op: 'remove', stage: i }, Math.min(i, n - 2), 'remove') }));
  const card = el('div', { class: `stage${st.bypass ? ' bypassed' : ''}`, 'data-stage': i, 'data-effect': st.effect }, head,
    el('div', { class: 'error stage-error', hidden: '' }));
  if (!spec) return card;
  for (const p of spec.params) card.append(paramControl(i, p, st.params[p.id]));
  return card;
}

const finite = (x) => typeof x === 'number' && Number.isFinite(x);

// One parameter: its name (a label for its control, nothing more), a default button named for
// assistive technology, the control, a line for what the control refused, and the doc.
function paramControl(stage, p, value) {
  const k = p.kind;
  const id = `param-${stage}-${p.id}`;
  const wrap = el('div', { class: 'param', 'data-param': p.id });
  const head = el('div', { class: 'pname' },
    el('label', { for: id, text: `${p.id}${p.unit ? ` (${p.unit})` : ''}`, title: p.range }),
    el('button', { text: 'default', class: 'small default', title: `Back to ${JSON.stringify(p.default)}`,
      'aria-label': `${p.id}: back to its default, ${JSON.stringify(p.default)}`,
      onclick: () => {
        setParam(stage, p.id, p.default);
        const fresh = paramControl(stage, p, p.default);
        wrap.replaceWith(fresh);
        fresh.querySelector('.default').focus();
      } }));
  wrap.append(head);
  const build = CONTROLS[k.type];
  if (!build) throw new Error(`no control for a parameter of type ${k.type}`);
  const control = el('div', { class: 'control' }, ...build(stage, p, value, id));
  wrap.append(control, el('div', { class: 'error param-error', role: 'alert', hidden: '' }), el('div', { class: 'doc', text: p.doc }));
  return wrap;
}

// What a control refused (not a number, out of range), beside it; cleared by the next good value.
function refusal(control, text) {
  const box = control.closest('.param').querySelector('.param-error');
  setHidden(box, !text);
  setText(box, text || '');
}

// One control per parameter type, keyed by the spec's type names (the server's test checks
// these keys against adverb_plugin::ParamType, and the hello message names the types).
const CONTROLS = Object.freeze({
  float: (stage, p, value, id) => numberControl(stage, p, value, false, id),
  int: (stage, p, value, id) => numberControl(stage, p, value, true, id),
  bool: (stage, p, value, id) => [el('input', { type: 'checkbox', id, ...(value ? { checked: '' } : {}), onchange: (ev) => setParam(stage, p.id, ev.target.checked) })],
  enum: (stage, p, value, id) => [enumControl(stage, p, value, id)],
  text: (stage, p, value, id) => [el('input', { type: 'text', id, value: value ?? '', ...(p.fills ? { list: 'posture-names' } : {}), onchange: (ev) => setParam(stage, p.id, ev.target.value) })],
  'float-list': (stage, p, value, id) => [listEditor(stage, p, value || [], id)],
  points: (stage, p, value, id) => [curveEditor(stage, p, value || [], id)],
});

// A slider and a number box (a number box alone when the range is open or huge). The box
// takes only numbers: anything else is refused beside it and the value stays; a number out of
// the range is clamped, and says so. Arrow keys step a hundredth of the range (Shift: a
// thousandth), PageUp/PageDown a tenth.
function numberControl(stage, p, value, whole, id) {
  const k = p.kind;
  const lo = finite(k.min) ? k.min : -Infinity, hi = finite(k.max) ? k.max : Infinity;
  const { coarse, fine } = stepsFor(lo, hi, value, whole);
  const num = el('input', { type: 'number', value, step: coarse, 'aria-label': `${p.id}, as a number`,
    ...(finite(k.min) ? { min: k.min } : {}), ...(finite(k.max) ? { max: k.max } : {}) });
  const slider = finite(k.min) && finite(k.max) && k.max - k.min < 1e7;
  const range = slider ? el('input', { type: 'range', id, min: k.min, max: k.max, step: fine, value, 'aria-label': p.id }) : null;
  if (!slider) num.id = id;
  let current = value;
  const show = (v, except) => { for (const c of [range, num]) if (c && c !== except) c.value = v; };
  const take = (v, control) => {
    const x = whole ? Math.round(v) : v;
    const clamped = Math.min(hi, Math.max(lo, x));
    refusal(num, clamped !== x ? `${x} is outside ${p.range}: ${clamped} is used` : '');
    current = clamped;
    show(clamped, clamped === x ? control : null);
    setParam(stage, p.id, clamped, control);
  };
  if (range) range.addEventListener('input', () => take(Number(range.value), range));
  num.addEventListener('input', () => {
    // A box that holds no number (empty, `abc`, a lone `-`) sends nothing until it does.
    if (num.value === '' || !Number.isFinite(Number(num.value))) return;
    const x = Number(num.value);
    if (x >= lo && x <= hi) take(x, num);
  });
  num.addEventListener('change', () => {
    const x = Number(num.value);
    if (num.value === '' || !Number.isFinite(x)) {
      refusal(num, `not a number: ${p.id} stays ${current}`);
      num.value = current;
    } else take(x, num);
  });
  for (const c of [range, num]) {
    if (!c) continue;
    c.addEventListener('keydown', (ev) => {
      const dir = { ArrowUp: 1, ArrowRight: 1, ArrowDown: -1, ArrowLeft: -1, PageUp: 10, PageDown: -10 }[ev.key];
      if (!dir) return;
      ev.preventDefault();
      const step = ev.shiftKey && Math.abs(dir) === 1 ? fine : coarse;
      const next = Number((current + dir * step).toPrecision(12));
      take(next, c);
    });
  }
  return range ? [range, num] : [num];
}

function enumControl(stage, p, value, id) {
  const sel = el('select', { id, onchange: (ev) => setParam(stage, p.id, ev.target.value) }, ...p.kind.values.map((v) => el('option', { value: v, text: v })));
  sel.value = value;
  return sel;
}

// Steps sized to the range: a hundredth of it rounded to 1, 2 or 5 of a power of ten (0.01 for
// 0..1, 0.1 for 0..10), and a tenth of that for fine moves.
function stepsFor(lo, hi, value, whole) {
  const round = (x) => { const e = 10 ** Math.floor(Math.log10(x)); const m = x / e; return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * e; };
  const span = Number.isFinite(hi - lo) ? hi - lo : Math.max(Math.abs(value) * 2, 1);
  const coarse = round(span / 100);
  return whole ? { coarse: Math.max(1, Math.round(coarse)), fine: 1 } : { coarse, fine: coarse / 10 };
}
S.stepsFor = stepsFor;

// A float list as one row per item (multires gains: one per band, band 0 the finest).
function listEditor(stage, p, items, id) {
  const k = p.kind;
  const box = el('div', { class: 'list', id, role: 'group', 'aria-label': p.id });
  const values = [...items];
  const bandLike = p.role === 'band-gains';
  const commit = (control) => setParam(stage, p.id, [...values], control);
  const draw = () => {
    box.replaceChildren();
    values.forEach((v, j) => {
      const item = bandLike ? `band ${j}` : `item ${j}`;
      const num = el('input', { type: 'number', value: v, step: 0.01, min: k.min, max: k.max, 'aria-label': `${p.id}, ${item}, as a number` });
      const range = el('input', { type: 'range', min: k.min, max: k.max, step: (k.max - k.min) / 400, value: v, 'aria-label': `${p.id}, ${item}` });
      range.addEventListener('input', () => { values[j] = Number(range.value); num.value = range.value; commit(range); });
      num.addEventListener('input', () => { if (num.value !== '') { values[j] = Number(num.value); range.value = num.value; commit(num); } });
      box.append(el('div', { class: 'item' }, el('span', { text: bandLike ? `band ${j}` : `#${j}` }), range, num));
    });
    box.append(el('div', { class: 'row' },
      el('button', { text: '+', title: 'Add an item', ...(values.length >= k.max_len ? { disabled: '' } : {}),
        onclick: () => { values.push(bandLike ? 1 : (finite(k.min) ? Math.max(k.min, 0) : 0)); commit(); draw(); } }),
      el('button', { text: '−', title: 'Remove the last item', ...(values.length <= k.min_len ? { disabled: '' } : {}),
        onclick: () => { values.pop(); commit(); draw(); } })));
  };
  draw();
  return box;
}

// A points table (x ascending) as a small curve: drag a point, double-click to add one,
// shift-click to remove one.
function curveEditor(stage, p, points, id) {
  const k = p.kind;
  const [x0, x1] = k.x.map((v, i) => (finite(v) ? v : (i ? 1 : -1)));
  const [y0, y1] = k.y.map((v, i) => (finite(v) ? v : (i ? 1 : -1)));
  const xs = [Math.max(x0, Math.min(...points.map((q) => q[0]), -1)), Math.min(x1, Math.max(...points.map((q) => q[0]), 1))];
  const ys = [Math.max(y0, Math.min(...points.map((q) => q[1]), -1)), Math.min(y1, Math.max(...points.map((q) => q[1]), 1))];
  const W = 260, H = 140;
  const c = el('canvas', { class: 'curve', id, width: W, height: H, tabindex: 0, role: 'img',
    'aria-label': `${p.id}: ${points.map((q) => `(${q[0]}, ${q[1]})`).join(' ')} (drag a point; double-click adds one, shift-click removes one)` });
  const pts = points.map((q) => [...q]);
  const px = (x) => ((x - xs[0]) / (xs[1] - xs[0] || 1)) * (W - 12) + 6;
  const py = (y) => H - 6 - ((y - ys[0]) / (ys[1] - ys[0] || 1)) * (H - 12);
  const ux = (X) => xs[0] + ((X - 6) / (W - 12)) * (xs[1] - xs[0]);
  const uy = (Y) => ys[0] + ((H - 6 - Y) / (H - 12)) * (ys[1] - ys[0]);
  const draw = () => {
    const g = c.getContext('2d');
    g.clearRect(0, 0, W, H);
    g.strokeStyle = '#eee'; g.beginPath(); g.moveTo(px(0), 0); g.lineTo(px(0), H); g.moveTo(0, py(0)); g.lineTo(W, py(0)); g.stroke();
    g.strokeStyle = '#1f5fbf'; g.lineWidth = 1.5; g.beginPath();
    pts.forEach((q, i) => (i ? g.lineTo(px(q[0]), py(q[1])) : g.moveTo(px(q[0]), py(q[1])))); g.stroke();
    g.fillStyle = '#1f5fbf'; for (const q of pts) { g.beginPath(); g.arc(px(q[0]), py(q[1]), 4, 0, 7); g.fill(); }
  };
  const round = (v) => Math.round(v * 1000) / 1000;
  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));
  let drag = -1, dragGesture = null;
  const at = (ev) => { const r = c.getBoundingClientRect(); return [(ev.clientX - r.left) * (W / r.width), (ev.clientY - r.top) * (H / r.height)]; };
  c.addEventListener('pointerdown', (ev) => {
    const [X, Y] = at(ev);
    const i = pts.findIndex((q) => Math.hypot(px(q[0]) - X, py(q[1]) - Y) < 7);
    if (i >= 0 && ev.shiftKey && pts.length > k.min_len) { pts.splice(i, 1); draw(); setParam(stage, p.id, pts.map((q) => [...q])); return; }
    drag = i; if (i >= 0) { c.setPointerCapture(ev.pointerId); dragGesture = { }; }
  });
  c.addEventListener('pointermove', (ev) => {
    if (drag < 0) return;
    const [X, Y] = at(ev);
    const lo = drag > 0 ? pts[drag - 1][0] + 1e-3 : x0, hi = drag < pts.length - 1 ? pts[drag + 1][0] - 1e-3 : x1;
    pts[drag] = [round(clamp(ux(X), lo, hi)), round(clamp(uy(Y), y0, y1))];
    draw(); setParam(stage, p.id, pts.map((q) => [...q]), dragGesture);
  });
  c.addEventListener('pointerup', () => { drag = -1; dragGesture = null; });
  c.addEventListener('dblclick', (ev) => {
    if (pts.length >= k.max_len) return;
    const [X, Y] = at(ev);
    const x = round(clamp(ux(X), x0, x1));
    if (pts.some((q) => q[0] === x)) return;
    pts.push([x, round(clamp(uy(Y), y0, y1))]); pts.sort((a, b) => a[0] - b[0]);
    draw(); setParam(stage, p.id, pts.map((q) => [...q]));
  });
  draw();
  return c;
}

function showStageErrors() {
  const errors = S.result ? S.result.errors : [];
  document.querySelectorAll('#stages .stage').forEach((card, i) => {
    const e = errors.filter((x) => x.stage === i).map((x) => x.message).join('\n');
    const box = card.querySelector('.stage-error');
    setHidden(box, !e); setText(box, e);
    if (card.classList.contains('failed') !== !!e) card.classList.toggle('failed', !!e);
  });
}

// ----- results and plots -----

function result(m, numbers) {
  const arrived = S.arrived;
  const t0 = performance.now();
  // Taken off the socket: the server may compute the next result while this one is drawn and
  // painted. This task runs only when the main thread is free, so a page slower than the drag
  // still gets one result per draw, never a queue (measured against acknowledging after the
  // paint: see docs/studio.md).
  send({ op: 'ack', seq: m.seq });
  S.result = { ...m, ...unpack(m.layout, numbers) };
  S.results += 1;
  S.pose = posesOf(S.result.rest, m.after, m.compare);
  S.pose.balance = m.pose_balance;
  drawPlots();
  const t1 = performance.now();
  updateFigure();
  // Text last: the canvases read their boxes' widths, and a change written before would make
  // that read lay the page out again.
  const clamped = m.clamped ? ` · ${m.clamped}` : '';
  const columns = m.layout.frames < m.frames ? ' (plotted per pixel column)' : '';
  setText($('timing'), `chain ${m.chain_ms.toFixed(1)} ms · ${m.frames} frames${columns}${clamped}`);
  showStageErrors();
  const draw_ms = performance.now() - t0, figure_ms = performance.now() - t1;
  const answered = [...S.pending.entries()].filter(([seq]) => m.by === S.me && seq <= m.input_seq);
  for (const [seq] of answered) S.pending.delete(seq);
  afterPaint(() => {
    const now = performance.now();
    for (const [seq, start] of answered) {
      performance.mark(`painted-${seq}`);
      performance.measure(`input-to-paint-${seq}`, `input-${seq}`, `painted-${seq}`);
      S.latencies.push({ seq, result: m.seq, ms: now - start, chain_ms: m.chain_ms, server_ms: m.server_ms,
        to_page_ms: arrived - start, parse_ms: t0 - arrived, draw_ms, figure_ms, to_paint_ms: now - t0 - draw_ms });
      // A studio stays open for hours of dragging: the marks go once measured (a running
      // trace has them already), and only the latest 2000 records stay.
      performance.clearMarks(`input-${seq}`); performance.clearMarks(`painted-${seq}`);
      performance.clearMeasures(`input-to-paint-${seq}`);
    }
    if (S.latencies.length > 2000) S.latencies.splice(0, S.latencies.length - 2000);
  });
  requestBands();
}

const dpr = () => window.devicePixelRatio || 1;

// Calls `f` once the next frame is painted: a message posted from the frame callback is
// delivered after that frame.
function afterPaint(f) {
  requestAnimationFrame(() => {
    const ch = new MessageChannel();
    ch.port1.onmessage = f;
    ch.port2.postMessage(0);
  });
}

function canvasFor(box, i, height) {
  let c = box.children[i];
  if (!c || c.tagName !== 'CANVAS') { c = el('canvas'); box.insertBefore(c, box.children[i] || null); }
  const w = Math.max(200, box.clientWidth);
  if (c.width !== Math.round(w * dpr())) { c.width = Math.round(w * dpr()); c.height = Math.round(height * dpr()); }
  return c;
}

// Draws `series` ({t, y, color, width}) over [0, duration] with min/max per pixel column, so a
// long signal costs its width, not its length. Without a `width` the line is one device pixel:
// a hairline is Skia's fast path, and without a GPU a wider stroke cost 2.5 ms of raster a plot
// on every drag step (at devicePixelRatio 2, a 1 px CSS line doubled the drag's latency; see
// docs/studio.md).
function drawSeries(g, W, H, span, lo, hi, s) {
  const n = s.y.length;
  if (!n) return;
  // `span`: a duration (from 0), or the timeline's view [t0, t1].
  const [t0, t1] = typeof span === 'number' ? [0, span] : span;
  const X = (t) => 40 + ((t - t0) / ((t1 - t0) || 1)) * (W - 46);
  const Y = (v) => H - 14 - ((v - lo) / (hi - lo || 1)) * (H - 24);
  g.strokeStyle = s.color; g.lineWidth = s.width ?? 1 / dpr(); g.beginPath();
  let col = -1, mn = 0, mx = 0, first = true;
  for (let i = 0; i < n; i++) {
    const x = Math.round(X(s.t[i]));
    const v = s.y[i];
    if (x !== col) {
      if (col >= 0) { g.lineTo(col, Y(mn)); g.lineTo(col, Y(mx)); }
      if (first) { g.moveTo(x, Y(v)); first = false; }
      col = x; mn = v; mx = v;
    } else { if (v < mn) mn = v; if (v > mx) mx = v; }
    if (i === n - 1) { g.lineTo(col, Y(mn)); g.lineTo(col, Y(mx)); g.lineTo(x, Y(v)); }
  }
  g.stroke();
  return { X, Y };
}

// The value range a plot shows: both signals, padded, snapped outward to a round step so that
// a drag that moves the result a little keeps the scale (and the back layer) as it was.
function plotRange(b, a) {
  let lo = Infinity, hi = -Infinity;
  for (const arr of [b, a]) if (arr) for (const v of arr) { if (v < lo) lo = v; if (v > hi) hi = v; }
  if (!Number.isFinite(lo)) { lo = 0; hi = 1; }
  const pad = (hi - lo) * 0.08 + 0.5; lo -= pad; hi += pad;
  const step = 10 ** Math.floor(Math.log10(hi - lo)) / 2;
  return { lo: Math.floor(lo / step) * step, hi: Math.ceil(hi / step) * step, digits: step < 1 ? 1 : 0 };
}

const PLOT_H = 96;

// Plot `i` of `box`: two stacked canvases. The back one (labels, the original with its
// keyframes, the joint's limits) is redrawn only when the scale changes; a drag step redraws
// the front one alone (the result, its cuts and slowed frames). Without a GPU every redrawn
// canvas is rastered again on each step (docs/studio.md).
function plotFor(box, i) {
  let p = box.children[i];
  if (!p || !p.classList.contains('plot')) {
    p = el('div', { class: 'plot' }, el('canvas', { class: 'back' }), el('canvas', { class: 'front' }));
    box.insertBefore(p, box.children[i] || null);
  }
  const w = Math.round(Math.max(200, box.clientWidth) * dpr());
  for (const c of p.children) if (c.width !== w) { c.width = w; c.height = Math.round(PLOT_H * dpr()); p.key = null; }
  return p;
}

function drawPlots() {
  const box = $('plots');
  if (!S.motion) return;
  const before = S.motion, after = S.result;
  const duration = plotDuration();
  const span = viewSpan();
  const B = $('show-b').checked ? S.compare : null;
  const H = PLOT_H;
  const names = S.picked || [];
  [...box.querySelectorAll('.plot')].slice(names.length).forEach((p) => p.remove());
  const joints = new Map(S.joints.map((j) => [j.name, j]));
  names.forEach((name, i) => {
    const p = plotFor(box, i);
    const [back, front] = p.children;
    const b = before.channels.get(name), a = after && after.channels.get(name);
    // A key dragged keeps its plot's scale until let go: a scale that grew under the pointer
    // would read the same place as a larger value, and the key would run away from it.
    const { lo, hi, digits } = keyDrag && keyDrag.channel === name ? keyDrag.range : plotRange(b, a);
    const W = back.width / dpr();
    const key = [name, W, lo, hi, span, before.opened, [...S.selected]].join();
    // The plot's scale, for the browser tests to find where a value is drawn.
    Object.assign(p.dataset, { channel: name, lo, hi, duration, t0: span[0], t1: span[1] });
    if (p.key !== key) {
      p.key = key;
      const g = back.getContext('2d');
      g.setTransform(dpr(), 0, 0, dpr(), 0, 0);
      g.clearRect(0, 0, W, H);
      g.fillStyle = '#444'; g.font = '11px sans-serif';
      g.fillText(name, 44, 11);
      g.fillStyle = '#999'; g.fillText(hi.toFixed(digits), 2, 14); g.fillText(lo.toFixed(digits), 2, H - 14);
      g.save(); g.beginPath(); g.rect(38, 0, W - 38, H); g.clip();
      const sb = b ? drawSeries(g, W, H, span, lo, hi, { t: before.times, y: b, color: '#aaa' }) : null;
      if (sb) {
        // Keys: grey dots, the selected ones larger and blue.
        const editable = !before.not_editable;
        if (before.frames <= 1000) for (let k = 0; k < before.frames; k++) {
          const sel = S.selected.has(k);
          g.fillStyle = sel ? '#1f5fbf' : '#888';
          g.beginPath(); g.arc(sb.X(before.times[k]), sb.Y(b[k]), sel ? 4.5 : (editable ? 3 : 2), 0, 7); g.fill();
        }
        // The joint's range, where the chain's result is cut.
        const j = joints.get(name);
        g.strokeStyle = 'rgba(192,57,43,.35)'; g.setLineDash([4, 3]);
        if (j) for (const lim of [j.min, j.max]) if (lim > lo && lim < hi) { g.beginPath(); g.moveTo(40, sb.Y(lim)); g.lineTo(W, sb.Y(lim)); g.stroke(); }
        g.setLineDash([]);
      }
      g.restore();
    }
    const g = front.getContext('2d');
    g.setTransform(dpr(), 0, 0, dpr(), 0, 0);
    g.clearRect(0, 0, W, H);
    if (span[0] > 0 || span[1] < duration) { g.save(); g.beginPath(); g.rect(38, 0, W - 38, H); g.clip(); }
    const bb = B && B.channels.get(name);
    if (bb) drawSeries(g, W, H, span, lo, hi, { t: B.times, y: bb, color: '#d35400' });
    if (a) {
      const sa = drawSeries(g, W, H, span, lo, hi, { t: after.times, y: a, color: '#1f5fbf' });
      if (!sa) { g.restore(); return; }
      // Each kind of mark is one path, filled once, and a slowed mark one a pixel column: a long
      // motion can have a mark on every frame sent, and a fill each cost 15 ms of raster a drag
      // step over 10^6 frames.
      g.fillStyle = '#c0392b'; g.beginPath();
      for (const k of after.clamps[name] || []) g.rect(sa.X(after.times[k]) - 1, sa.Y(a[k]) - 3, 3, 6);
      g.fill();
      g.fillStyle = '#e08e0b'; g.beginPath();
      let last = NaN;
      for (const k of after.slowed) {
        const x = Math.round(sa.X(after.times[k]));
        if (x !== last) { g.moveTo(x, H - 12); g.lineTo(x - 3, H - 6); g.lineTo(x + 3, H - 6); g.closePath(); }
        last = x;
      }
      g.fill();
      // Frames under the balance margin: a bar along the bottom, one pixel column each.
      g.fillStyle = '#8e44ad'; g.beginPath();
      last = NaN;
      for (const k of after.balance.below) {
        const x = Math.round(sa.X(after.times[k]));
        if (x !== last) g.rect(x - 1, H - 4, 3, 4);
        last = x;
      }
      g.fill();
    }
    g.restore();
  });
  S.plotted = { names, duration, span };
  drawRuler();
  placeCursor();
}

// What the plot of `channel` shows of the result (for the tests).
S.plotData = (channel) => {
  const a = S.result && S.result.channels.get(channel);
  return a ? { t: Array.from(S.result.times), y: Array.from(a) } : null;
};

function requestBands() {
  const i = S.chain.selected;
  const st = i != null ? S.chain.stages[i] : null;
  const spec = st && specOf(st.effect);
  const has = spec && spec.params.some((p) => p.role === 'band-gains');
  $('bands-box').hidden = !has;
  if (has && S.picked && S.picked.length) send({ op: 'bands', stage: i, channel: S.picked[0] });
}

function bands(m, numbers) {
  const n = m.frames;
  const times = numbers.subarray((m.bands + 1) * n, (m.bands + 2) * n);
  $('bands-title').textContent = `Bands of stage ${m.stage + 1}'s input, ${m.channel}: band 0 the finest, then the coarse rest`;
  const box = $('bands');
  const rows = [];
  for (let k = 0; k < m.bands; k++) rows.push({ label: `band ${k}`, y: numbers.subarray((k + 1) * n, (k + 2) * n) });
  rows.push({ label: 'coarse (G_fb)', y: numbers.subarray(0, n) });
  [...box.querySelectorAll('canvas')].slice(rows.length).forEach((c) => c.remove());
  const duration = n ? times[n - 1] : 1;
  rows.forEach((r, i) => {
    const c = canvasFor(box, i, 56);
    const g = c.getContext('2d'); g.setTransform(dpr(), 0, 0, dpr(), 0, 0);
    const W = c.width / dpr(); g.clearRect(0, 0, W, 56);
    let lo = Infinity, hi = -Infinity; for (const v of r.y) { if (v < lo) lo = v; if (v > hi) hi = v; }
    if (hi - lo < 1e-6) { lo -= 1; hi += 1; }
    drawSeries(g, W, 56, duration, lo, hi, { t: times, y: r.y, color: '#6a1b9a' });
    g.fillStyle = '#444'; g.font = '11px sans-serif'; g.fillText(`${r.label} (${(hi - lo).toFixed(2)}°)`, 44, 11);
  });
  S.bands = m;
}

// ----- the robot view -----

// The figure in 3D on a 2D canvas: the server sends each limb's points (the profile's
// kinematics, planted on the stance foot, as `adverb figure`); the page projects them through
// an orbit camera (drag to turn, wheel to zoom) and paints far parts first. A WebGL scene was
// tried first: without a GPU (headless Chromium, software-only browsers) each of its renders
// cost 14 ms of a drag's 16 ms budget; this costs well under one.
// Distances are the KHR-1's; `scale` (the figure's size against it, from the server) scales them.
const view3d = { yaw: -0.6, pitch: 0.25, dist: 900, target: [0, 0, -40], floor: null, drawn: null, scale: 1 };

function setupView() {
  const view = $('view');
  if ($('figure')) return;
  const c = el('canvas', { id: 'figure' });
  view.append(c);
  const fit = () => {
    c.width = view.clientWidth * dpr(); c.height = view.clientHeight * dpr();
    c.style.width = `${view.clientWidth}px`; c.style.height = `${view.clientHeight}px`;
    view3d.drawn = null; updateFigure();
  };
  let drag = null;
  c.addEventListener('pointerdown', (ev) => { drag = [ev.clientX, ev.clientY]; c.setPointerCapture(ev.pointerId); });
  c.addEventListener('pointermove', (ev) => {
    if (!drag) return;
    view3d.yaw -= (ev.clientX - drag[0]) * 0.01;
    view3d.pitch = Math.max(-1.4, Math.min(1.4, view3d.pitch + (ev.clientY - drag[1]) * 0.01));
    drag = [ev.clientX, ev.clientY];
    view3d.drawn = null; updateFigure();
  });
  c.addEventListener('pointerup', () => { drag = null; });
  c.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    const k = view3d.scale;
    view3d.dist = Math.max(300 * k, Math.min(3000 * k, view3d.dist * (ev.deltaY > 0 ? 1.1 : 1 / 1.1)));
    view3d.drawn = null; updateFigure();
  }, { passive: false });
  new ResizeObserver(fit).observe(view);
  fit();
}

// Body frame (x forward, y left, z up, mm) to the canvas: [x, y, distance from the eye].
function project(p, W, H) {
  const { yaw, pitch, dist, target } = view3d;
  const x = p[0] - target[0], y = p[1] - target[1], z = p[2] - target[2];
  const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
  const toward = x * cy - y * sy, right = x * sy + y * cy; // yaw 0: the robot faces the eye
  const depth = toward * cp + z * sp, up = z * cp - toward * sp;
  const d = dist - depth, f = (H * 1.6) / Math.max(d, 1);
  return [W / 2 + right * f, H * 0.55 - up * f, d, f];
}

// One pose's parts to paint: limb segments, joints, head, torso.
function parts(points, colour, alpha, W, H, out) {
  const limbs = S.body.limbs;
  let k = 0;
  const origins = new Map();
  for (const l of limbs) {
    const pts = [];
    for (let i = 0; i < l.points; i++, k++) pts.push([points[k * 3], points[k * 3 + 1], points[k * 3 + 2]]);
    origins.set(l.name, pts[0]);
    const pr = pts.map((q) => project(q, W, H));
    for (let i = 0; i + 1 < pr.length; i++) out.push({ kind: 'bone', a: pr[i], b: pr[i + 1], d: (pr[i][2] + pr[i + 1][2]) / 2, colour, alpha });
    for (const q of pr) out.push({ kind: 'joint', a: q, d: q[2] - 1, colour, alpha });
  }
  const ring = S.body.torso.map((n) => origins.get(n)).filter(Boolean).map((q) => project(q, W, H));
  if (ring.length >= 3) out.push({ kind: 'torso', ring, d: ring.reduce((a, q) => a + q[2], 0) / ring.length + 15, colour, alpha });
  const head = origins.get('head');
  if (head) {
    const q = project([head[0], head[1], head[2] + S.body.head_radius * 0.9], W, H);
    out.push({ kind: 'head', a: q, r: S.body.head_radius, d: q[2], colour, alpha });
  }
}

function drawRobot() {
  const c = $('figure');
  if (!c || !S.body) return;
  const W = c.width / dpr(), H = c.height / dpr();
  const g = c.getContext('2d');
  g.setTransform(dpr(), 0, 0, dpr(), 0, 0);
  g.fillStyle = '#eef1f5'; g.fillRect(0, 0, W, H);
  const before = S.pose && S.pose.before, after = S.pose && S.pose.after;
  if (view3d.floor == null && before && before.length) {
    let lo = Infinity; for (let i = 2; i < before.length; i += 3) lo = Math.min(lo, before[i]);
    view3d.floor = lo;
  }
  const floor = view3d.floor ?? -160;
  // The floor: a grid under the stance foot.
  g.strokeStyle = '#d3d8de'; g.lineWidth = 1;
  const k = view3d.scale, w = 300 * k;
  for (let v = -w; v <= w; v += 50 * k) {
    for (const [a, b] of [[[v, -w, floor], [v, w, floor]], [[-w, v, floor], [w, v, floor]]]) {
      const p = project(a, W, H), q = project(b, W, H);
      if (p[2] > 1 && q[2] > 1) { g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke(); }
    }
  }
  drawBalance(g, floor, W, H);
  const items = [];
  if (before && $('ghost').checked) parts(before, '136,136,136', 0.35, W, H, items);
  const ghostB = S.pose && S.pose.b;
  if (ghostB && ghostB.length && $('show-b').checked) parts(ghostB, '211,84,0', 0.55, W, H, items);
  if (after) parts(after, '31,95,191', 1, W, H, items);
  items.sort((a, b) => b.d - a.d);
  g.lineCap = 'round';
  for (const it of items) {
    const shade = Math.max(0.55, Math.min(1, 1.25 - it.d / (view3d.dist * 1.6)));
    g.globalAlpha = it.alpha;
    const [r0, g0, b0] = it.colour.split(',').map(Number);
    const col = `rgb(${r0 * shade | 0},${g0 * shade | 0},${b0 * shade | 0})`;
    if (it.kind === 'bone') {
      g.strokeStyle = col; g.lineWidth = 14 * it.a[3];
      g.beginPath(); g.moveTo(it.a[0], it.a[1]); g.lineTo(it.b[0], it.b[1]); g.stroke();
    } else if (it.kind === 'joint') {
      g.fillStyle = '#fff'; g.beginPath(); g.arc(it.a[0], it.a[1], 4.5 * it.a[3], 0, 7); g.fill();
    } else if (it.kind === 'torso') {
      g.fillStyle = col; g.beginPath(); it.ring.forEach((q, i) => (i ? g.lineTo(q[0], q[1]) : g.moveTo(q[0], q[1]))); g.closePath(); g.fill();
    } else if (it.kind === 'head') {
      g.fillStyle = col; g.beginPath(); g.arc(it.a[0], it.a[1], it.r * it.a[3], 0, 7); g.fill();
    }
  }
  g.globalAlpha = 1;
}

// The colour of a balance margin: green at the robot's margin or more, orange under it, red
// outside (the robot falls); the same as `adverb balance -o`.
const marginColour = (mm, min) => (mm < 0 ? '#d62728' : mm < min ? '#ff9614' : '#2ca02c');

// Under the figure, on the floor: the support polygon of the soles on the ground, the centre of
// mass's projection (a dot) and the zero-moment point (a cross) at the cursor's frame, each
// coloured by its margin; and the result's worst margins in words.
function drawBalance(g, floor, W, H) {
  const b = S.pose && S.pose.balance;
  if (b && b.polygon.length >= 3) {
    const ring = b.polygon.map(([x, y]) => project([x, y, floor], W, H));
    g.fillStyle = 'rgba(44,160,44,0.16)'; g.strokeStyle = '#3c763d'; g.lineWidth = 2;
    g.beginPath(); ring.forEach((q, i) => (i ? g.lineTo(q[0], q[1]) : g.moveTo(q[0], q[1]))); g.closePath();
    g.fill(); g.stroke();
    const com = project([b.com[0], b.com[1], floor], W, H);
    g.fillStyle = marginColour(b.com_margin_mm, b.min_margin_mm);
    g.beginPath(); g.arc(com[0], com[1], 6, 0, 7); g.fill();
    const zmp = project([b.zmp[0], b.zmp[1], floor], W, H);
    g.strokeStyle = marginColour(b.zmp_margin_mm, b.min_margin_mm); g.lineWidth = 3;
    g.beginPath();
    g.moveTo(zmp[0] - 6, zmp[1] - 6); g.lineTo(zmp[0] + 6, zmp[1] + 6);
    g.moveTo(zmp[0] + 6, zmp[1] - 6); g.lineTo(zmp[0] - 6, zmp[1] + 6);
    g.stroke();
  }
  const summary = S.result && S.result.balance && S.result.balance.summary;
  if (summary) {
    // One clause a line: "worst margins: static …;" over "dynamic …".
    g.font = '11px sans-serif'; g.fillStyle = '#4a5560';
    const lines = summary.split(/; |: (?=static)| \(/).slice(0, 3);
    lines.forEach((line, i) => g.fillText(line, 8, H - 8 - 14 * (lines.length - 1 - i), W - 16));
  }
}

function updateFigure() {
  const dur = Math.max(S.motion ? S.motion.duration : 0, S.result ? S.result.duration : 0);
  const scrub = $('scrub');
  if (Number(scrub.max) !== (dur || 1)) scrub.max = dur || 1;
  if (Number(scrub.value) !== S.t) scrub.value = S.t;
  setText($('time'), `${S.t.toFixed(2)} s / ${dur.toFixed(2)} s`);
  placeCursor();
  // Only when the pose, the camera or the ghost changed.
  const balance = S.pose && S.pose.balance ? JSON.stringify(S.pose.balance) : '';
  const summary = S.result && S.result.balance ? S.result.balance.summary : '';
  const key = S.pose ? `${S.pose.after.join()}|${S.pose.before.join()}|${S.pose.b ? S.pose.b.join() : ''}|${$('ghost').checked}|${$('show-b').checked}|${balance}|${summary}` : 'none';
  if (key === view3d.drawn) return;
  view3d.drawn = key;
  drawRobot();
}

// The figure at a new cursor time comes from the server (the same kinematics as `adverb
// figure`); one request at a time, the latest time next.
let poseInFlight = false, poseWanted = null;
function requestPose(t) {
  if (poseInFlight) { poseWanted = t; return; }
  poseInFlight = true;
  send({ op: 'pose', t });
}
// The figures of a pose frame: the result's, the original's from `after`, the compared
// preset's from `compare`.
const posesOf = (numbers, after, compare) => ({
  after: numbers.subarray(0, after),
  before: numbers.subarray(after, compare ?? numbers.length),
  b: compare != null ? numbers.subarray(compare) : null,
});
function posed(m, numbers) {
  S.pose = posesOf(numbers, m.after, m.compare);
  S.pose.balance = m.balance;
  S.poses = (S.poses || 0) + 1;
  poseInFlight = false;
  if (poseWanted != null) { const t = poseWanted; poseWanted = null; requestPose(t); }
  updateFigure();
}

function placeCursor() {
  const box = $('plots');
  const W = Math.max(200, box.clientWidth);
  // A transform moves the cursor's layer without repainting the plots under it.
  const px = tToX(S.t, W);
  setHidden($('cursor'), px < 38 || px > W);
  const x = `translateX(${px.toFixed(1)}px)`;
  if ($('cursor').style.transform !== x) $('cursor').style.transform = x;
}

$('scrub').addEventListener('input', (ev) => moveCursor(Number(ev.target.value)));
$('ghost').addEventListener('change', updateFigure);
let last = null;
function tick(now) {
  if (!S.playing) return;
  const dur = Math.max(S.motion ? S.motion.duration : 0, S.result ? S.result.duration : 0);
  if (last != null) S.t += (now - last) / 1000;
  last = now;
  if (S.t > dur) { if ($('loop').checked) S.t = 0; else { S.t = dur; S.playing = false; $('play-pause').textContent = '▶'; } }
  updateFigure();
  requestPose(S.t);
  requestAnimationFrame(tick);
}
$('play-pause').addEventListener('click', () => {
  S.playing = !S.playing; last = null;
  $('play-pause').textContent = S.playing ? '❚❚' : '▶';
  if (S.playing) requestAnimationFrame(tick);
});

// ----- play on the robot -----

$('play-robot').addEventListener('click', () => send({ op: 'play' }));
$('stop-robot').addEventListener('click', () => send({ op: 'stop' }));
$('home-robot').addEventListener('click', () => send({ op: 'home' }));

// One state, as the studio says it: never "playing … stopped".
const PLAY_STATES = Object.freeze({
  idle: () => 'idle: nothing played yet',
  waiting: (m, what) => `${what}: waiting for the robot`,
  playing: (m, what) => `${what}: playing, frame ${m.sent} of ${m.frames}`,
  done: (m, what) => `${what}: played, all ${m.frames} frames`,
  stopped: (m, what) => `${what}: stopped at frame ${m.sent} of ${m.frames}`,
  refused: (m, what) => `${what}: not played`,
  homing: () => 'going home',
  home: () => 'home reached',
});

function play(m) {
  S.lastPlay = m;
  // While the robot plays the result, the cursor and the figure follow the frames sent.
  if (m.studio && m.t != null && ['playing', 'done', 'stopped'].includes(m.state)) {
    S.followed += 1;
    moveCursor(m.t);
  }
  const what = m.studio ? 'result' : 'conversation motion';
  const timing = m.sent ? ` · lateness ${m.late_ms.toFixed(2)} ms (worst ${m.worst_late_ms.toFixed(2)} ms)` : '';
  const note = m.note && !['home', 'homing'].includes(m.state) ? ` · ${m.note}` : '';
  const where = m.state === 'idle' ? '' : ` on ${S.port}`;
  setText($('play-status'), `${PLAY_STATES[m.state](m, what)}${where}${timing}${note}`);
}

// ----- conversation and mood -----

// Each emotion's colour comes from the rules (the mood message lists them in the wheel's
// order, each with its colour); the last mood message says which there are.
const colour = (name) => ((S.mood && S.mood.emotions.find((e) => e.name === name)) || { colour: '#777' }).colour;

$('chat-form').addEventListener('submit', (ev) => {
  ev.preventDefault();
  const text = $('chat-input').value.trim();
  const bytes = new TextEncoder().encode(text).length;
  const tooLong = S.limits && bytes > S.limits.line;
  setHidden($('chat-error'), !tooLong);
  if (tooLong) {
    setText($('chat-error'), `not sent: the line has ${bytes} bytes, more than the ${S.limits.line / 1024} KiB a line may have`);
    return;
  }
  if (text) send({ op: 'say', text });
  $('chat-input').value = '';
});

function chatLine(line) {
  const log = $('chat-log');
  log.append(el('div', { class: 'you', text: `you: ${line.you}` }));
  if (line.reply) log.append(el('div', { class: 'bot', text: `robot: ${line.reply}` }));
  if (line.motion) {
    log.append(el('div', { class: 'meta' }, `${line.motion} · ${line.chain} `,
      line.opened ? el('button', { class: 'small open-chat', text: `open ${line.opened} in the editor`,
        title: 'Puts the conversation\'s motion and chain on the bench (Undo brings back your work)',
        onclick: () => send({ op: 'open', name: line.opened }) }) : null));
  }
  for (const n of line.notes || []) log.append(el('div', { class: 'meta', text: `note: ${n}` }));
  log.scrollTop = log.scrollHeight;
}

function mood(m) {
  S.mood = m;
  if (m.log) { $('chat-log').replaceChildren(); m.log.forEach(chatLine); }
  if (m.line) chatLine(m.line);
  $('region').textContent = `${m.region} (${m.emotion} ${m.intensity.toFixed(2)})`;
  $('region').style.color = colour(m.emotion);
  $('physical').textContent = `physical: ${m.physical}`;
  $('bpm').textContent = `${m.bpm.toFixed(0)} bpm`;
  $('heart').style.animationDuration = `${60 / Math.max(m.bpm, 1)}s`;
  if (m.line) $('fired').textContent = (m.line.fired || []).length ? `rules fired: ${m.line.fired.join(' · ')}` : 'no rule fired';
  wheel(m);
  moodChart(m);
}

function wheel(m) {
  const svg = $('wheel');
  const ns = 'http://www.w3.org/2000/svg';
  svg.replaceChildren();
  const n = Math.max(m.emotions.length, 1);
  m.emotions.forEach(({ name, colour: col }, i) => {
    const a0 = ((i - 0.5) / n) * 2 * Math.PI - Math.PI / 2, a1 = ((i + 0.5) / n) * 2 * Math.PI - Math.PI / 2;
    const current = m.emotion === name;
    const r = current ? 30 + 70 * m.intensity : 100;
    const path = document.createElementNS(ns, 'path');
    const p = (a, rr) => `${(Math.cos(a) * rr).toFixed(1)},${(Math.sin(a) * rr).toFixed(1)}`;
    path.setAttribute('d', `M0,0 L${p(a0, r)} A${r},${r} 0 0 1 ${p(a1, r)} Z`);
    path.setAttribute('fill', col);
    path.setAttribute('fill-opacity', current ? 0.95 : 0.18);
    path.setAttribute('stroke', '#fff');
    if (current) path.setAttribute('data-current', name);
    svg.append(path);
    const t = document.createElementNS(ns, 'text');
    const am = (a0 + a1) / 2;
    t.setAttribute('x', (Math.cos(am) * 78).toFixed(1)); t.setAttribute('y', (Math.sin(am) * 78 + 3).toFixed(1));
    t.setAttribute('text-anchor', 'middle'); t.setAttribute('font-size', '9');
    t.textContent = name;
    svg.append(t);
  });
}

function moodChart(m) {
  const c = $('mood-chart');
  const W = Math.max(300, c.clientWidth), H = 160;
  if (c.width !== Math.round(W * dpr())) { c.width = Math.round(W * dpr()); c.height = Math.round(H * dpr()); }
  const g = c.getContext('2d');
  g.setTransform(dpr(), 0, 0, dpr(), 0, 0);
  g.clearRect(0, 0, W, H);
  g.fillStyle = '#999'; g.font = '11px sans-serif';
  g.fillText('intensity per emotion over the conversation', 6, 12);
  const n = m.turns.length;
  if (!n) return;
  const X = (i) => 30 + (n > 1 ? (i / (n - 1)) * (W - 40) : 0);
  const Y = (v) => H - 16 - v * (H - 36);
  g.strokeStyle = '#eee'; for (const v of [0, 0.5, 1]) { g.beginPath(); g.moveTo(30, Y(v)); g.lineTo(W, Y(v)); g.stroke(); g.fillText(v.toFixed(1), 4, Y(v) + 3); }
  const names = [...new Set(m.turns.map((t) => t.emotion))];
  for (const name of names) {
    g.strokeStyle = colour(name); g.lineWidth = 2; g.beginPath();
    m.turns.forEach((t, i) => { const v = t.emotion === name ? t.intensity : 0; i ? g.lineTo(X(i), Y(v)) : g.moveTo(X(i), Y(v)); });
    g.stroke();
    g.fillStyle = colour(name);
    m.turns.forEach((t, i) => { if (t.emotion === name) { g.beginPath(); g.arc(X(i), Y(t.intensity), 3, 0, 7); g.fill(); } });
  }
  g.fillStyle = '#999';
  g.fillText(`turn 1`, 30, H - 3); if (n > 1) g.fillText(`turn ${n}`, W - 44, H - 3);
  names.forEach((name, k) => { g.fillStyle = colour(name); g.fillText(name, 90 + k * 70, H - 3); });
}

// ----- rules -----

function rules(m) {
  S.rules = m;
  const text = $('rules-text');
  // This tab's own typing comes back: its text is newer than the echo.
  if (m.by !== S.me && text.value !== m.text) {
    const [a, b] = [text.selectionStart, text.selectionEnd];
    text.value = m.text;
    if (document.activeElement === text) text.setSelectionRange(a, b);
  }
  setHidden($('rules-confirm'), true);
  $('rules-path').textContent = m.path ? `rules file: ${m.path}` : 'bundled rules (edits stay in memory: start with --rules FILE to save)';
  $('rules-reload').disabled = !m.path;
  const err = $('rules-error');
  err.hidden = !m.error;
  err.textContent = m.error ? m.error.message : '';
  // An error's line is scrolled into view (16 px a line, as the editor's CSS sets).
  if (m.error && m.error.line && m.by == null) text.scrollTop = Math.max(0, (m.error.line - 6) * 16);
  $('rules-status').textContent = m.saved || (m.error ? 'not applied: the rules in use stay' : '');
  gutter();
}

function gutter() {
  const lines = $('rules-text').value.split('\n').length;
  const bad = S.rules && S.rules.error ? S.rules.error.line : null;
  const g = $('rules-gutter');
  g.replaceChildren(...Array.from({ length: lines }, (_, i) => (i + 1 === bad ? el('span', { class: 'bad', text: `${i + 1}` }) : `${i + 1}`)).flatMap((x) => [x, '\n']));
  g.scrollTop = $('rules-text').scrollTop;
}
// Typing is kept by the studio (a restart keeps it; Undo takes it back): sent after a short
// pause, and a pause of a second or more starts a new step of the history.
let rulesTimer = null, rulesGesture = 0, rulesTyped = 0;
$('rules-text').addEventListener('input', () => {
  gutter();
  const now = performance.now();
  if (now - rulesTyped > 1000) rulesGesture = ++gestures;
  rulesTyped = now;
  clearTimeout(rulesTimer);
  rulesTimer = setTimeout(() => send({ op: 'rules-edit', text: $('rules-text').value, gesture: rulesGesture }), 250);
});
$('rules-text').addEventListener('scroll', () => { $('rules-gutter').scrollTop = $('rules-text').scrollTop; });
$('rules-apply').addEventListener('click', () => send({ op: 'rules-apply', text: $('rules-text').value }));
// Reloading over edits not applied asks first (and Undo still brings them back).
$('rules-reload').addEventListener('click', () => {
  if (S.rules && $('rules-text').value !== S.rules.applied) setHidden($('rules-confirm'), false);
  else send({ op: 'rules-reload' });
});
$('rules-reload-anyway').addEventListener('click', () => { setHidden($('rules-confirm'), true); send({ op: 'rules-reload' }); });
$('rules-keep').addEventListener('click', () => setHidden($('rules-confirm'), true));

// ----- golden cases -----

function goldenList(m) {
  $('golden-dir').textContent = m.dir ? `cases in ${m.dir}` : 'no golden folder (start with --golden DIR)';
  $('golden-cases').replaceChildren(...m.cases.map((c) => el('tr', { 'data-case': c, onclick: () => send({ op: 'golden', case: c }) },
    el('td', { text: c }), el('td', { class: 'status', text: '' }))));
}

$('golden-run-all').addEventListener('click', () => { S.golden.clear(); send({ op: 'golden' }); });

function goldenResult(m, numbers) {
  S.golden.set(m.case, m);
  const row = document.querySelector(`#golden-cases tr[data-case="${CSS.escape(m.case)}"] .status`);
  if (row) { row.textContent = m.passed ? 'pass' : 'FAIL'; row.className = `status ${m.passed ? 'pass' : 'fail'}`; }
  const all = [...S.golden.values()];
  $('golden-summary').textContent = `${all.filter((x) => x.passed).length} passed, ${all.filter((x) => !x.passed).length} failed`;
  if (m.passed) return;
  const d = $('golden-detail');
  d.replaceChildren(el('h3', { text: m.case }), el('div', { class: 'error', text: m.message }));
  let off = 0;
  for (const ch of m.channels || []) {
    const e = numbers.subarray(off, off + ch.expected); off += ch.expected;
    const a = numbers.subarray(off, off + ch.actual); off += ch.actual;
    const c = el('canvas'); d.append(el('div', { class: 'small', text: `${ch.name}: expected (grey) vs actual (blue)` }), c);
    c.width = Math.max(300, d.clientWidth) * dpr(); c.height = 120 * dpr();
    const g = c.getContext('2d'); g.setTransform(dpr(), 0, 0, dpr(), 0, 0);
    const W = c.width / dpr();
    let lo = Infinity, hi = -Infinity; for (const arr of [e, a]) for (const v of arr) { if (v < lo) lo = v; if (v > hi) hi = v; }
    if (hi - lo < 1e-6) { lo -= 1; hi += 1; }
    const n = Math.max(e.length, a.length, 2);
    const idx = (arr) => Float32Array.from(arr, (_, i) => i);
    drawSeries(g, W, 120, n - 1, lo, hi, { t: idx(e), y: e, color: '#aaa', width: 3 });
    drawSeries(g, W, 120, n - 1, lo, hi, { t: idx(a), y: a, color: '#1f5fbf', width: 1.2 });
  }
}

// ----- the timeline -----

// One view of time for every plot, [t0, t1] seconds (`S.view` null: the whole motion), one
// ruler above them, and the cursor shared with the robot view.
function plotDuration() {
  return Math.max(S.motion ? S.motion.duration : 0, S.result ? S.result.duration : 0, S.compare ? S.compare.duration : 0);
}
function viewSpan() {
  const d = plotDuration() || 1;
  return S.view ? [S.view[0], S.view[1]] : [0, d];
}
const plotWidth = () => Math.max(200, $('plots').clientWidth);
const tToX = (t, W) => { const [a, b] = viewSpan(); return 40 + ((t - a) / ((b - a) || 1)) * (W - 46); };
const xToT = (x, W) => { const [a, b] = viewSpan(); return a + ((x - 40) / (W - 46)) * (b - a); };
function setView(a, b) {
  const d = plotDuration() || 1;
  const span = Math.max(0.05, Math.min(d, b - a));
  const start = Math.max(0, Math.min(a, d - span));
  S.view = span >= d ? null : [start, start + span];
  drawPlots();
}
function zoomAt(t, factor) { const [a, b] = viewSpan(); setView(t - (t - a) * factor, t + (b - t) * factor); }
function pan(dt) { const [a, b] = viewSpan(); setView(a + dt, b + dt); }
S.setView = setView;

function drawRuler() {
  const c = $('ruler');
  const W = plotWidth(), H = 22;
  if (c.width !== Math.round(W * dpr())) { c.width = Math.round(W * dpr()); c.height = Math.round(H * dpr()); }
  const g = c.getContext('2d');
  g.setTransform(dpr(), 0, 0, dpr(), 0, 0);
  g.clearRect(0, 0, W, H);
  const [a, b] = viewSpan();
  const raw = (b - a) / 8, e = 10 ** Math.floor(Math.log10(raw)), m = raw / e;
  const step = (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * e;
  g.strokeStyle = '#bbb'; g.fillStyle = '#666'; g.font = '10px sans-serif'; g.beginPath();
  for (let t = Math.ceil(a / step) * step; t <= b + 1e-9; t += step) {
    const x = Math.round(tToX(t, W)) + 0.5;
    g.moveTo(x, H - 8); g.lineTo(x, H);
    g.fillText(`${Number(t.toFixed(3))} s`, x + 2, H - 10);
  }
  g.stroke();
  // The whole motion, and where the view is in it.
  const d = plotDuration() || 1;
  g.fillStyle = 'rgba(31,95,191,.25)';
  g.fillRect(40 + (a / d) * (W - 46), 0, Math.max(2, ((b - a) / d) * (W - 46)), 3);
}

// Wheel on the ruler zooms about the pointer (on the plots with Ctrl; Shift pans); dragging
// the ruler pans; + and − zoom, ← → pan, 0 shows all.
function wheelTime(ev, always) {
  if (!always && !ev.ctrlKey && !ev.shiftKey) return;
  ev.preventDefault();
  const W = plotWidth(), r = $('plots').getBoundingClientRect();
  const t = xToT(ev.clientX - r.left, W);
  if (ev.shiftKey) { const [a, b] = viewSpan(); pan(((ev.deltaY || ev.deltaX) > 0 ? 0.1 : -0.1) * (b - a)); }
  else zoomAt(t, ev.deltaY > 0 ? 1.25 : 0.8);
}
$('ruler').addEventListener('wheel', (ev) => wheelTime(ev, true), { passive: false });
$('plots').addEventListener('wheel', (ev) => wheelTime(ev, false), { passive: false });
let rulerDrag = null;
$('ruler').addEventListener('pointerdown', (ev) => { rulerDrag = ev.clientX; $('ruler').setPointerCapture(ev.pointerId); });
$('ruler').addEventListener('pointermove', (ev) => {
  if (rulerDrag == null) return;
  const [a, b] = viewSpan();
  pan(-((ev.clientX - rulerDrag) / (plotWidth() - 46)) * (b - a));
  rulerDrag = ev.clientX;
});
$('ruler').addEventListener('pointerup', () => { rulerDrag = null; });
function timelineKey(ev) {
  const [a, b] = viewSpan();
  const k = { '+': () => zoomAt(S.t, 0.8), '=': () => zoomAt(S.t, 0.8), '-': () => zoomAt(S.t, 1.25),
    ArrowLeft: () => pan(-0.1 * (b - a)), ArrowRight: () => pan(0.1 * (b - a)), 0: () => setView(0, Infinity) }[ev.key];
  if (!k || ev.ctrlKey || ev.metaKey) return false;
  ev.preventDefault(); k();
  return true;
}
$('ruler').addEventListener('keydown', timelineKey);

// The cursor: the plots, the robot view and the pose editor all show this time.
function moveCursor(t) {
  S.t = Math.max(0, t);
  updateFigure();
  requestPose(S.t);
  showPose();
}

// ----- editing the verb: keys in the plots -----

const editable = () => S.motion && !S.motion.not_editable && S.motion.frames === S.motion.layout.source_frames;
const keyAt = (t) => { if (!editable()) return -1; const ts = S.motion.times; for (let k = 0; k < ts.length; k++) if (Math.abs(ts[k] - t) < 1e-3) return k; return -1; };
const snapped = (v) => (S.snap ? Math.round(v / S.snap) * S.snap : v);

// A key edit carries an input number, as a slider's does: the latency marks pair with the
// result that answers it (the studio bench measures a key's drag this way).
function sendKey(frame, values, t, control) {
  const seq = ++S.inputSeq;
  S.pending.set(seq, performance.now());
  performance.mark(`input-${seq}`);
  const m = { op: 'key', frame, values, seq, gesture: gesture(control) };
  if (t != null) m.t = t;
  send(m);
}

// The plot under a pointer event: its channel, scale and the pointer's place in it.
function plotAt(ev) {
  const plot = ev.target.closest && ev.target.closest('.plot');
  if (!plot) return null;
  const r = plot.getBoundingClientRect();
  const lo = Number(plot.dataset.lo), hi = Number(plot.dataset.hi), H = PLOT_H;
  const x = ev.clientX - r.left, y = ev.clientY - r.top;
  return { plot, channel: plot.dataset.channel, x, y, W: r.width,
    Y: (v) => H - 14 - ((v - lo) / (hi - lo || 1)) * (H - 24),
    V: (yy) => lo + ((H - 14 - yy) / (H - 24)) * (hi - lo) };
}

let keyDrag = null;
$('plots').addEventListener('pointerdown', (ev) => {
  const at = plotAt(ev);
  if (!at || !S.motion || ev.button !== 0) return;
  $('plots').focus({ preventScroll: true });
  const ys = S.motion.channels.get(at.channel);
  let hit = -1, best = 8;
  if (editable() && ys) {
    for (let k = 0; k < S.motion.frames; k++) {
      const d = Math.hypot(tToX(S.motion.times[k], at.W) - at.x, at.Y(ys[k]) - at.y);
      if (d < best) { best = d; hit = k; }
    }
  }
  $('plots').setPointerCapture(ev.pointerId);
  if (hit >= 0) {
    if (ev.shiftKey) { if (S.selected.has(hit)) S.selected.delete(hit); else S.selected.add(hit); }
    else if (!S.selected.has(hit)) S.selected = new Set([hit]);
    const range = plotRange(ys, S.result && S.result.channels.get(at.channel));
    keyDrag = { frame: hit, channel: at.channel, plot: at.plot, control: {}, moved: false, x0: at.x, y0: at.y, range, sent: '' };
    moveCursor(S.motion.times[hit]);
  } else keyDrag = { box: true, plot: at.plot, x0: at.x, y0: at.y, top: at.plot.offsetTop, moved: false, shift: ev.shiftKey };
  drawPlots(); keyPanel();
});
$('plots').addEventListener('pointermove', (ev) => {
  if (!keyDrag) return;
  const r = keyDrag.plot.getBoundingClientRect();
  const at = { ...plotAt({ target: keyDrag.plot, clientX: ev.clientX, clientY: ev.clientY }), x: ev.clientX - r.left, y: ev.clientY - r.top };
  if (Math.hypot(at.x - keyDrag.x0, at.y - keyDrag.y0) > 2) keyDrag.moved = true;
  if (!keyDrag.moved) return;
  if (keyDrag.box) {
    const box = $('box');
    const [x0, x1] = [Math.min(keyDrag.x0, at.x), Math.max(keyDrag.x0, at.x)];
    Object.assign(box.style, { left: `${x0}px`, width: `${x1 - x0}px`, top: `${keyDrag.top}px`, height: `${PLOT_H}px` });
    setHidden(box, false);
    return;
  }
  // A drag moves the key's value (snapped to the servo's step) and its time (Alt: the value
  // alone); the first key starts the motion and keeps its time.
  const v = snapped(at.V(at.y));
  const t = ev.altKey || keyDrag.frame === 0 ? null : Math.max(0, xToT(at.x, at.W));
  // A move within the snap of the last one sent says nothing new.
  const sent = `${v} ${t}`;
  if (sent === keyDrag.sent) return;
  keyDrag.sent = sent;
  sendKey(keyDrag.frame, { [keyDrag.channel]: v }, t, keyDrag.control);
});
$('plots').addEventListener('pointerup', (ev) => {
  const d = keyDrag;
  keyDrag = null;
  if (!d) return;
  if (!d.box) drawPlots(); // the scale fits the edited key again
  else {
    setHidden($('box'), true);
    const W = plotWidth(), r = d.plot.getBoundingClientRect(), x = ev.clientX - r.left;
    if (!d.moved) {
      // A click: the cursor goes there (and the selection goes, unless Shift).
      if (!d.shift) S.selected = new Set();
      moveCursor(xToT(x, W));
    } else if (editable()) {
      const [ta, tb] = [xToT(Math.min(d.x0, x), W), xToT(Math.max(d.x0, x), W)];
      if (!d.shift) S.selected = new Set();
      S.motion.times.forEach((t, k) => { if (t >= ta && t <= tb) S.selected.add(k); });
    }
    drawPlots(); keyPanel();
  }
});
$('plots').addEventListener('dblclick', (ev) => {
  const at = plotAt(ev);
  if (!at || !editable()) return;
  send({ op: 'key-add', t: Math.max(0, xToT(at.x, at.W)), values: { [at.channel]: snapped(at.V(at.y)) } });
});
$('plots').addEventListener('keydown', (ev) => {
  if (timelineKey(ev)) return;
  const ctrl = ev.ctrlKey || ev.metaKey;
  if ((ev.key === 'Delete' || ev.key === 'Backspace') && S.selected.size) { ev.preventDefault(); deleteKeys(); }
  else if (ctrl && ev.key.toLowerCase() === 'c') { ev.preventDefault(); copyKeys(); }
  else if (ctrl && ev.key.toLowerCase() === 'v') { ev.preventDefault(); pasteKeys(); }
});

const selectedKeys = () => [...S.selected].sort((a, b) => a - b);
function deleteKeys() { send({ op: 'key-delete', frames: selectedKeys() }); S.selected = new Set(); }
// The clipboard holds every channel of the copied keys, their times from the first.
function copyKeys() {
  const ks = selectedKeys();
  if (!ks.length) return;
  const t0 = S.motion.times[ks[0]];
  S.clip = ks.map((k) => ({ dt: S.motion.times[k] - t0,
    values: Object.fromEntries(S.motion.names.map((n) => [n, S.motion.channels.get(n)[k]])) }));
  notice(`copied ${ks.length} key${ks.length > 1 ? 's' : ''}: Ctrl+V pastes them at the cursor`);
}
function pasteKeys() { if (S.clip) send({ op: 'key-paste', t: S.t, keys: S.clip }); }

// The bar under the plots: what is selected, its speed byte and duration, and what to do.
function keyPanel() {
  const ks = editable() ? selectedKeys() : [];
  setHidden($('key-panel'), !ks.length);
  if (!ks.length) return;
  const ts = S.motion.times;
  setText($('key-info'), ks.length === 1 ? `key ${ks[0] + 1} at ${ts[ks[0]].toFixed(3)} s` : `${ks.length} keys, ${ts[ks[0]].toFixed(2)}–${ts[ks[ks.length - 1]].toFixed(2)} s`);
  const sp = $('key-speed');
  if (!sp.options.length) sp.replaceChildren(el('option', { value: '', text: '—' }), ...[0, 1, 2, 3, 4, 5, 6, 7].map((v) => el('option', { value: v, text: `${v}${v === 0 ? ' (fastest)' : v === 7 ? ' (slowest)' : ''}` })));
  const speeds = new Set(ks.map((k) => (S.motion.speed ? S.motion.speed[k] : '')));
  sp.value = speeds.size === 1 ? String([...speeds][0]) : '';
  const k = ks[0];
  const dur = ks.length === 1 && k + 1 < ts.length ? ts[k + 1] - ts[k] : null;
  $('key-duration').disabled = dur == null;
  if (document.activeElement !== $('key-duration')) $('key-duration').value = dur == null ? '' : dur.toFixed(3);
}
$('key-speed').addEventListener('change', (ev) => {
  if (ev.target.value === '') return;
  for (const frame of selectedKeys()) send({ op: 'key-timing', frame, speed: Number(ev.target.value) });
});
$('key-duration').addEventListener('change', (ev) => {
  const v = Number(ev.target.value), ks = selectedKeys();
  if (ks.length === 1 && Number.isFinite(v) && v > 0) send({ op: 'key-timing', frame: ks[0], duration_s: v });
});
$('key-delete').addEventListener('click', deleteKeys);
$('key-copy').addEventListener('click', copyKeys);
$('key-paste').addEventListener('click', pasteKeys);
$('key-stretch').addEventListener('click', () => {
  const ks = selectedKeys();
  if (ks.length < 2) { notice('select two keys or more: the span from the first to the last is stretched', true); return; }
  send({ op: 'key-stretch', from: ks[0], to: ks[ks.length - 1], factor: Number($('key-factor').value) });
});
$('key-mirror').addEventListener('click', () => send({ op: 'mirror', frames: selectedKeys(), side: 'swap' }));
$('mirror-all').addEventListener('click', () => send({ op: 'mirror', side: 'swap' }));
$('revert').addEventListener('click', () => send({ op: 'revert' }));
$('new-motion').addEventListener('click', () => send({ op: 'new-motion', t: S.t }));
$('verb-save').addEventListener('click', () => {
  const name = $('verb-name').value.trim();
  if (!name) { notice('give the verb a name to save it by', true); return; }
  send({ op: 'save-motion', name, format: $('verb-format').value, force: $('verb-force').checked });
});

// ----- editing the verb: the pose at the cursor -----

// One slider and number per servo, grouped by limb, within the profile's limits. On a key,
// a move edits that key live (one step per drag); between keys the pose is held here until
// "Set key" adds it.
const poseControls = new Map();
let posePending = {};
function poseEditor() {
  const box = $('pose-servos');
  poseControls.clear(); posePending = {};
  const groups = new Map();
  for (const j of S.joints) {
    const g = j.limb || 'other';
    if (!groups.has(g)) groups.set(g, []);
    groups.get(g).push(j);
  }
  box.replaceChildren(...[...groups].map(([limb, joints]) => el('details', { open: '' }, el('summary', { text: limb }),
    ...joints.map((j) => {
      const id = `servo-${j.name}`;
      const range = el('input', { type: 'range', id, min: j.min, max: j.max, step: S.snap || 0.1, value: j.home, 'aria-label': j.name });
      const num = el('input', { type: 'number', min: j.min, max: j.max, step: S.snap || 0.1, value: j.home, 'aria-label': `${j.name}, as a number` });
      const row = el('div', { class: 'servo', 'data-joint': j.name }, el('label', { for: id, text: j.name, title: `${j.min}..${j.max}°, home ${j.home}°${j.mirror ? `; mirrors ${j.mirror}` : ''}` }), range, num);
      const take = (v, control) => {
        const x = Math.min(j.max, Math.max(j.min, snapped(v)));
        range.value = x; num.value = x;
        const k = keyAt(S.t);
        if (k >= 0) sendKey(k, { [j.name]: x }, null, control);
        else { posePending[j.name] = x; row.classList.add('changed'); }
      };
      range.addEventListener('input', () => take(Number(range.value), range));
      num.addEventListener('change', () => { if (num.value !== '' && Number.isFinite(Number(num.value))) take(Number(num.value), num); });
      poseControls.set(j.name, { range, num, row, joint: j });
      return row;
    }))));
  const limbs = (S.body ? S.body.limbs.map((l) => l.name) : []).filter((l) => S.joints.some((j) => j.limb === l && j.side && j.side !== 'centre'));
  $('copy-limb').replaceChildren(...limbs.map((l) => el('option', { value: l, text: l })));
  showPose();
}

// The motion's pose at time t: each joint linearly between the keys around t, as the plots
// draw it (home for a joint the motion does not move).
function poseAt(t) {
  const out = {};
  if (!S.motion) return out;
  const ts = S.motion.times, n = S.motion.frames;
  let i = 0;
  while (i + 1 < n && ts[i + 1] <= t) i++;
  const w = i + 1 < n && ts[i + 1] > ts[i] ? Math.min(1, Math.max(0, (t - ts[i]) / (ts[i + 1] - ts[i]))) : 0;
  for (const [name, y] of S.motion.channels) out[name] = y[i] + (y[Math.min(i + 1, n - 1)] - y[i]) * w;
  return out;
}
S.poseAt = poseAt;

function showPose() {
  if (!poseControls.size) return;
  const ok = editable();
  const k = ok ? keyAt(S.t) : -1;
  setText($('pose-at'), !S.motion ? '' : !ok ? '(this motion is not edited key by key)' : k >= 0 ? `key ${k + 1} at ${S.t.toFixed(2)} s` : `${S.t.toFixed(2)} s, between keys: Set key adds one`);
  for (const id of ['pose-set-key', 'capture', 'pose-mirror', 'pose-copy-limb']) $(id).disabled = !ok;
  $('pose-mirror').disabled = $('pose-copy-limb').disabled = k < 0;
  if (k >= 0) posePending = {};
  const pose = poseAt(S.t);
  for (const [name, c] of poseControls) {
    if (c.row.contains(document.activeElement) || name in posePending) continue;
    c.row.classList.remove('changed');
    const v = name in pose ? Math.round(pose[name] * 100) / 100 : c.joint.home;
    if (Number(c.range.value) !== v) { c.range.value = v; c.num.value = v; }
  }
}
$('pose-set-key').addEventListener('click', () => {
  send({ op: 'key-add', t: S.t, values: posePending });
  posePending = {};
});
$('pose-mirror').addEventListener('click', () => { const k = keyAt(S.t); if (k >= 0) send({ op: 'mirror', frames: [k], side: 'swap' }); });
$('pose-copy-limb').addEventListener('click', () => { const k = keyAt(S.t); if (k >= 0) send({ op: 'mirror', frames: [k], limb: $('copy-limb').value }); });
$('capture').addEventListener('click', () => send({ op: 'capture', t: S.t }));
$('save-posture').addEventListener('click', () => {
  const name = $('posture-name').value.trim();
  if (!name) { notice('give the posture a name', true); return; }
  send({ op: 'save-posture', t: S.t, name });
  const list = $('posture-names');
  if (list && ![...list.options].some((o) => o.value === name)) list.append(el('option', { value: name }));
});

// ----- chain presets and A/B -----

function presets(m) {
  S.presets = m;
  setText($('presets-dir'), `in ${m.dir}`);
  const keep = $('presets').value;
  $('presets').replaceChildren(...m.names.map((n) => el('option', { value: n, text: n })));
  if (m.names.includes(keep)) $('presets').value = keep;
  $('compare').replaceChildren(el('option', { value: '', text: 'none' }), ...m.names.map((n) => el('option', { value: n, text: n })));
  $('compare').value = m.compare || '';
  for (const id of ['preset-load', 'preset-rename', 'preset-delete']) $(id).disabled = !m.names.length;
}
const presetName = () => $('preset-name').value.trim();
$('preset-save').addEventListener('click', () => {
  if (!presetName()) { notice('give the preset a name', true); return; }
  send({ op: 'preset-save', name: presetName(), force: $('preset-force').checked });
});
$('preset-load').addEventListener('click', () => send({ op: 'preset-load', name: $('presets').value }));
$('preset-rename').addEventListener('click', () => {
  if (!presetName()) { notice('type the new name beside Save as', true); return; }
  send({ op: 'preset-rename', from: $('presets').value, to: presetName(), force: $('preset-force').checked });
});
$('preset-delete').addEventListener('click', () => send({ op: 'preset-delete', name: $('presets').value }));
$('compare').addEventListener('change', (ev) => send({ op: 'compare', preset: ev.target.value || null }));
$('show-b').addEventListener('change', () => { drawPlots(); view3d.drawn = null; updateFigure(); });

// The compared preset's result: drawn orange under the result, its figure an orange ghost.
function compared(m, numbers) {
  S.compare = m.name ? { ...m, ...unpack(m.layout, numbers) } : null;
  const e = m.errors.map((x) => `B, stage ${x.stage + 1}: ${x.message}`).join('\n');
  setHidden($('compare-error'), !e);
  setText($('compare-error'), e);
  drawPlots();
}

// ----- tabs -----

document.querySelectorAll('nav#tabs button').forEach((b) => b.addEventListener('click', () => {
  document.querySelectorAll('nav#tabs button').forEach((x) => x.classList.toggle('active', x === b));
  document.querySelectorAll('section.tab').forEach((s) => { s.hidden = s.id !== `tab-${b.dataset.tab}`; });
  if (b.dataset.tab === 'rules') gutter();
}));

window.addEventListener('resize', () => { drawPlots(); });
connect();
