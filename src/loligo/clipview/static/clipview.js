// The clip viewer: loads a clip's description and its binary buffers from the server, then plays it.
import { COLORS, PoseTrack, SceneView } from './scene.js';
import { ErrorPanel } from './errors.js';
import { showSizes } from './sizes.js';

const ARRAYS = { float32: Float32Array, uint16: Uint16Array, uint32: Uint32Array };
const $ = id => document.getElementById(id);

const state = {
  meta: null, tracks: null, frame: 0, playing: true, speed: 1, loop: true, hoveredBone: -1,
  ready: false, loadMs: null, error: null, drawn: 0, frameTimes: [],
};
const scene = new SceneView($('scene'));
const errors = new ErrorPanel(pick => {
  state.hoveredBone = pick ? pick.bone : -1;
  if (pick) { state.playing = false; state.frame = pick.sample; }
  scene.setHighlight(state.meta.error?.worst_bone ?? -1, state.hoveredBone);
});

function setStatus(text, bad = false) {
  $('status').textContent = text;
  $('status').classList.toggle('bad', bad);
}

async function fetchOk(url) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: ${response.status} ${await response.text()}`);
  return response;
}

async function loadClip(index) {
  state.ready = false;
  setStatus('loading…');
  const started = performance.now();
  const meta = await (await fetchOk(`api/meta?clip=${index}`)).json();
  const buffers = {};
  await Promise.all(Object.entries(meta.buffers).map(async ([name, d]) => {
    buffers[name] = new ARRAYS[d.dtype](await (await fetchOk(`api/buffer?clip=${index}&name=${name}`)).arrayBuffer());
  }));
  const bones = meta.parents.length;
  const tracks = { reference: new PoseTrack(buffers.reference, bones) };
  if (buffers.candidate) tracks.candidate = new PoseTrack(buffers.candidate, bones);
  const skin = buffers.skin_positions ? {
    positions: buffers.skin_positions, indices: buffers.skin_indices, vertexJoints: buffers.skin_joints,
    vertexWeights: buffers.skin_weights, joints: meta.skin.joints,
    reference: buffers.skin_reference, candidate: buffers.skin_candidate,
  } : null;
  Object.assign(state, { meta, tracks, frame: 0, hoveredBone: -1 });
  $('mesh-label').hidden = !skin;
  $('clip-title').textContent = `${meta.file}${meta.name ? ` (${meta.name})` : ''}: ${bones} bones, ` +
    `${meta.samples} samples at ${+meta.sample_rate.toPrecision(6)} Hz, ${meta.duration.toFixed(2)} s`;
  $('scrub').max = meta.samples - 1;
  scene.setClip(meta, tracks, skin);
  scene.setHighlight(meta.error?.worst_bone ?? -1, -1);
  applyStyle();
  errors.setClip(meta, buffers.errors ?? null);
  showSizes(meta);
  showLegend(meta);
  render();
  state.loadMs = performance.now() - started;
  state.ready = true;
  setStatus(`loaded in ${(state.loadMs / 1000).toFixed(2)} s`);
}

function showLegend(meta) {
  const swatch = color => `<i style="background:#${color.toString(16).padStart(6, '0')}"></i>`;
  let html = `${swatch(COLORS.reference)}raw`;
  if (meta.candidate) {
    html += `${swatch(COLORS.candidate)}${meta.candidate.label}${swatch(COLORS.worst)}worst bone ` +
      `(${meta.bone_names[meta.error.worst_bone]})`;
  }
  $('legend').innerHTML = html;
}

function applyStyle() {
  scene.sideBySide = document.querySelector('input[name=layout]:checked').value === 'side';
  scene.follow = $('follow').checked;
  scene.setStyle($('capsules').checked, $('mesh').checked);
}

function render() {
  const { meta } = state;
  scene.draw(state.frame);
  errors.draw(state.frame, state.hoveredBone);
  const shown = Math.round(state.frame);
  if (document.activeElement !== $('scrub') || state.playing) $('scrub').value = shown;
  $('clock').textContent = `${(state.frame / meta.sample_rate).toFixed(3)} / ${meta.duration.toFixed(3)} s · ` +
    `frame ${shown} / ${meta.samples - 1}`;
  $('play').textContent = state.playing ? '||' : '▶';
  state.drawn += 1;
}

function tick(now) {
  const dt = state.last === undefined ? 0 : Math.min((now - state.last) / 1000, 0.25);
  state.last = now;
  if (state.ready) {
    if (state.playing) {
      const last = state.meta.samples - 1;
      state.frame += dt * state.meta.sample_rate * state.speed;
      if (state.frame > last) {
        if (state.loop && last > 0) state.frame %= last;
        else { state.frame = last; state.playing = false; }
      }
    }
    render();
    state.frameTimes.push(now);
    if (state.frameTimes.length > 120) state.frameTimes.shift();
  }
  requestAnimationFrame(tick);
}

function step(by) {
  state.playing = false;
  state.frame = Math.min(Math.max(Math.round(state.frame) + by, 0), state.meta.samples - 1);
}

function wireControls() {
  $('play').onclick = () => {
    if (!state.playing && state.frame >= state.meta.samples - 1) state.frame = 0;
    state.playing = !state.playing;
  };
  $('step-back').onclick = () => step(-1);
  $('step-forward').onclick = () => step(1);
  $('scrub').oninput = () => { state.playing = false; state.frame = Number($('scrub').value); };
  $('speed').onchange = () => { state.speed = Number($('speed').value); };
  $('loop').onchange = () => { state.loop = $('loop').checked; };
  for (const input of document.querySelectorAll('#scene-controls input')) input.onchange = applyStyle;
  window.addEventListener('keydown', e => {
    if (e.target.tagName === 'SELECT') return;
    if (e.key === ' ') { e.preventDefault(); $('play').click(); }
    if (e.key === 'ArrowLeft') { e.preventDefault(); step(-1); }
    if (e.key === 'ArrowRight') { e.preventDefault(); step(1); }
  });
}

async function start() {
  wireControls();
  requestAnimationFrame(tick);
  const clips = await (await fetchOk('api/clips')).json();
  const picker = $('clip-picker');
  picker.hidden = clips.length < 2;
  picker.replaceChildren(...clips.map(c => Object.assign(document.createElement('option'), { value: c.index, textContent: c.file })));
  picker.onchange = () => loadClip(Number(picker.value)).catch(fail);
  await loadClip(0);
}

function fail(error) {
  state.error = String(error.message ?? error);
  setStatus(state.error, true);
}

// For scripts and tests: the state the page shows, and a way to move it.
window.clipView = {
  get ready() { return state.ready; },
  get loadMs() { return state.loadMs; },
  get error() { return state.error; },
  get meta() { return state.meta; },
  frame: () => state.frame,
  setFrame(f) { state.playing = false; state.frame = f; render(); },
  redraw: () => render(),
  pose: name => Array.from(scene.skeletons[name].pose),
  screenPoint: (name, bone) => scene.screenPoint(name, bone),
  heatmap: () => errors.summary(),
  fps() {
    const t = state.frameTimes;
    return t.length < 2 ? 0 : ((t.length - 1) * 1000) / (t[t.length - 1] - t[0]);
  },
  load: index => loadClip(index),
};

start().catch(fail);
