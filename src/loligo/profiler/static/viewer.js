// The loligo profiler page: threads as horizontal lines, scopes as nested bars coloured by the core they
// started on. Data: Chrome trace events polled from /api/events (times in microseconds).
"use strict";

const GUTTER = 150; // px of thread names left of the plot
const AXIS = 28; // px of time axis at the top
const BAR = 16; // px per nesting level
const ROW_GAP = 14; // px between a thread's line and its first bar, and after its last bar
const LIVE_FRAMES = 600; // live: frames kept in the page
const FOLLOW_FRAMES = 3; // live: frames shown while following
const PALETTE = ["#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#b07aa1", "#edc948", "#76b7b2", "#ff9da7",
                 "#9c755f", "#86bcb6", "#d37295", "#a0cbe8"];

const state = {
  threads: new Map(), // tid -> {tid, name, bars: [{name, ts, dur, core, depth}], depths, dirty}
  frames: [], // [{ts, index}]
  counters: new Map(), // name -> latest value
  cores: new Set(),
  generation: null,
  next: 0,
  live: false,
  status: "",
  dropped: 0,
  t0: 0,
  t1: 1,
  viewSet: false,
  drawn: [], // bars drawn in the current view, with their rectangles (CSS px)
  drawnKey: "",
  needsDraw: true,
};

const canvas = document.getElementById("canvas");
const ctx = canvas.getContext("2d");
const tooltip = document.getElementById("tooltip");
const follow = document.getElementById("follow");

function coreColour(core) {
  return core < 0 ? "#999999" : PALETTE[core % PALETTE.length];
}

function formatDuration(us) {
  if (us >= 1000) return (us / 1000).toFixed(3) + " ms";
  return us.toFixed(us >= 10 ? 1 : 3) + " \u00b5s";
}

function thread(tid) {
  let t = state.threads.get(tid);
  if (!t) {
    t = { tid, name: "thread " + tid, bars: [], depths: 1, dirty: false };
    state.threads.set(tid, t);
  }
  return t;
}

function reset() {
  state.threads.clear();
  state.frames = [];
  state.counters.clear();
  state.cores.clear();
  state.viewSet = false;
}

function addEvents(events) {
  for (const e of events) {
    const tid = String(e.pid) + ":" + String(e.tid);
    if (e.ph === "X") {
      const core = e.args && Number.isInteger(e.args.core) ? e.args.core : -1;
      const t = thread(tid);
      t.bars.push({ name: e.name, ts: e.ts, dur: e.dur, core, depth: 0 });
      t.dirty = true;
      state.cores.add(core);
    } else if (e.ph === "M" && e.name === "thread_name") {
      thread(tid).name = e.args.name;
    } else if (e.ph === "C") {
      for (const [key, value] of Object.entries(e.args || {})) {
        state.counters.set(key === "value" ? e.name : e.name + "." + key, value);
      }
    } else if ((e.ph === "i" || e.ph === "I") && e.name === "frame") {
      state.frames.push({ ts: e.ts, index: e.args ? e.args.index : state.frames.length });
    }
  }
  if (state.live && state.frames.length > LIVE_FRAMES) {
    state.frames.sort((a, b) => a.ts - b.ts);
    const cut = state.frames[state.frames.length - LIVE_FRAMES].ts;
    state.frames = state.frames.filter((f) => f.ts >= cut);
    for (const t of state.threads.values()) t.bars = t.bars.filter((b) => b.ts + b.dur >= cut);
  }
}

// Depth of each bar from how the scopes nest: sorted by start (longer first on ties), a bar is one level
// below every earlier bar still open when it starts.
function layout(t) {
  t.bars.sort((a, b) => a.ts - b.ts || b.dur - a.dur);
  const open = [];
  let depths = 1;
  for (const bar of t.bars) {
    while (open.length && open[open.length - 1] <= bar.ts) open.pop();
    bar.depth = open.length;
    open.push(bar.ts + bar.dur);
    depths = Math.max(depths, open.length);
  }
  t.depths = depths;
  t.dirty = false;
}

function extent() {
  let lo = Infinity;
  let hi = -Infinity;
  for (const t of state.threads.values()) {
    for (const b of t.bars) {
      lo = Math.min(lo, b.ts);
      hi = Math.max(hi, b.ts + b.dur);
    }
  }
  return lo <= hi ? [lo, hi] : [0, 1];
}

function fit() {
  const [lo, hi] = extent();
  const pad = (hi - lo) * 0.02 || 1;
  setRange(lo - pad, hi + pad);
}

function followLatest() {
  const frames = state.frames.slice().sort((a, b) => a.ts - b.ts);
  const [, hi] = extent();
  const first = frames.length > FOLLOW_FRAMES ? frames[frames.length - FOLLOW_FRAMES - 1].ts : extent()[0];
  state.t0 = first;
  state.t1 = Math.max(hi, first + 1);
  state.needsDraw = true;
}

function setRange(t0, t1) {
  if (!(t1 > t0)) return;
  state.t0 = t0;
  state.t1 = t1;
  state.viewSet = true;
  state.needsDraw = true;
}

function stopFollowing() {
  if (state.live && follow.checked) follow.checked = false;
}

function sortedThreads() {
  // Threads in the order they first appear in the data: the engine's main thread first.
  return Array.from(state.threads.values()).filter((t) => t.bars.length);
}

function plotWidth() {
  return canvas.clientWidth - GUTTER;
}

function timeToX(ts) {
  return GUTTER + ((ts - state.t0) / (state.t1 - state.t0)) * plotWidth();
}

function niceStep(span, pixels) {
  const raw = span / Math.max(1, pixels / 90);
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function draw() {
  state.needsDraw = false;
  const threads = sortedThreads();
  for (const t of threads) if (t.dirty) layout(t);
  const width = canvas.clientWidth;
  let height = AXIS;
  for (const t of threads) height += ROW_GAP + t.depths * BAR + ROW_GAP;
  height = Math.max(height + 10, 120);
  const dpr = window.devicePixelRatio || 1;
  canvas.style.height = height + "px";
  canvas.width = Math.round(width * dpr);
  canvas.height = Math.round(height * dpr);
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, width, height);
  ctx.font = "12px system-ui, sans-serif";
  ctx.textBaseline = "middle";

  // Time axis: milliseconds since the start of the trace, as many decimals as the tick step needs.
  const step = niceStep(state.t1 - state.t0, plotWidth());
  const decimals = Math.max(0, Math.min(6, -Math.floor(Math.log10(step / 1000))));
  ctx.strokeStyle = "#ddd";
  ctx.fillStyle = "#666";
  for (let ts = Math.ceil(state.t0 / step) * step; ts <= state.t1; ts += step) {
    const x = timeToX(ts);
    ctx.beginPath();
    ctx.moveTo(x, AXIS - 6);
    ctx.lineTo(x, height);
    ctx.stroke();
    ctx.fillText((ts / 1000).toFixed(decimals) + " ms", x + 3, 10);
  }
  // Frame markers.
  ctx.strokeStyle = "#c33";
  ctx.setLineDash([4, 3]);
  for (const f of state.frames) {
    if (f.ts < state.t0 || f.ts > state.t1) continue;
    const x = timeToX(f.ts);
    ctx.beginPath();
    ctx.moveTo(x, AXIS - 10);
    ctx.lineTo(x, height);
    ctx.stroke();
    ctx.fillStyle = "#c33";
    ctx.fillText("frame " + f.index, x + 3, AXIS - 6);
  }
  ctx.setLineDash([]);

  const drawn = [];
  let y = AXIS;
  ctx.save();
  ctx.beginPath();
  ctx.rect(GUTTER, 0, plotWidth(), height);
  ctx.clip();
  for (const t of threads) {
    const lineY = y + ROW_GAP / 2;
    ctx.strokeStyle = "#000";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(GUTTER, lineY);
    ctx.lineTo(width, lineY);
    ctx.stroke();
    ctx.lineWidth = 1;
    const top = y + ROW_GAP;
    for (const b of t.bars) {
      if (b.ts > state.t1) break; // sorted by start
      if (b.ts + b.dur < state.t0) continue;
      const x0 = timeToX(b.ts);
      const w = Math.max(1, timeToX(b.ts + b.dur) - x0);
      const by = top + b.depth * BAR;
      ctx.fillStyle = coreColour(b.core);
      ctx.fillRect(x0, by, w, BAR - 2);
      if (w > 30) {
        ctx.fillStyle = "#fff";
        ctx.save();
        ctx.beginPath();
        ctx.rect(Math.max(x0, GUTTER), by, w, BAR - 2);
        ctx.clip();
        ctx.fillText(b.name, Math.max(x0, GUTTER) + 3, by + (BAR - 2) / 2);
        ctx.restore();
      }
      drawn.push({ name: b.name, dur: b.dur, core: b.core, thread: t.name, x: x0, y: by, w, h: BAR - 2 });
    }
    y = top + t.depths * BAR + ROW_GAP;
  }
  ctx.restore();
  // Thread names in the gutter.
  y = AXIS;
  ctx.fillStyle = "#222";
  for (const t of threads) {
    ctx.fillText(t.name, 6, y + ROW_GAP / 2);
    y += ROW_GAP + t.depths * BAR + ROW_GAP;
  }
  state.drawn = drawn;
  publishDrawn();
}

function publishDrawn() {
  const counts = new Map();
  for (const b of state.drawn) counts.set(b.name, (counts.get(b.name) || 0) + 1);
  const names = Array.from(counts.keys()).sort();
  const key = names.map((n) => n + "\u0000" + counts.get(n)).join("\u0001");
  if (key === state.drawnKey) return;
  state.drawnKey = key;
  const list = document.getElementById("drawn-bars");
  list.replaceChildren(
    ...names.map((n) => {
      const li = document.createElement("li");
      li.textContent = n;
      li.dataset.count = counts.get(n);
      return li;
    }),
  );
}

function updateLegend() {
  const legend = document.getElementById("legend");
  const cores = Array.from(state.cores).sort((a, b) => a - b);
  const key = cores.join(",");
  if (legend.dataset.key === key) return;
  legend.dataset.key = key;
  legend.replaceChildren(
    ...cores.map((core) => {
      const item = document.createElement("span");
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      swatch.style.background = coreColour(core);
      item.append(swatch, core < 0 ? "core unknown" : "core " + core);
      return item;
    }),
  );
}

function updateStatus() {
  let scopes = 0;
  for (const t of state.threads.values()) scopes += t.bars.length;
  const parts = [state.status, scopes + " scopes", state.frames.length + " frames"];
  if (state.dropped) parts.push(state.dropped + " frames dropped by the engine for this viewer");
  for (const [name, value] of state.counters) parts.push(name + " = " + value);
  document.getElementById("status").textContent = parts.join(" \u00b7 ");
}

function barAt(x, y) {
  for (let i = state.drawn.length - 1; i >= 0; i--) {
    const b = state.drawn[i];
    const slack = b.w < 3 ? (3 - b.w) / 2 : 0;
    if (x >= b.x - slack && x <= b.x + b.w + slack && y >= b.y && y <= b.y + b.h) return b;
  }
  return null;
}

async function poll() {
  try {
    const generation = state.generation === null ? "" : "&generation=" + state.generation;
    const reply = await (await fetch("api/events?since=" + state.next + generation)).json();
    if (reply.reset) reset();
    state.generation = reply.generation;
    state.next = reply.next;
    state.live = reply.live;
    state.status = reply.status;
    state.dropped = reply.dropped;
    document.getElementById("source").textContent = (reply.live ? "live: " : "file: ") + reply.source;
    document.getElementById("follow-label").hidden = !reply.live;
    if (reply.events.length || reply.reset) {
      addEvents(reply.events);
      if (state.live && follow.checked) followLatest();
      else if (!state.viewSet) fit();
      updateLegend();
      state.needsDraw = true;
    }
    updateStatus();
  } catch (err) {
    state.status = "viewer server unreachable (" + err + ")";
    updateStatus();
  }
  if (state.live || state.generation === null) setTimeout(poll, 250);
}

function frameLoop() {
  if (state.needsDraw) draw();
  requestAnimationFrame(frameLoop);
}

// Zoom around the pointer.
canvas.addEventListener(
  "wheel",
  (ev) => {
    ev.preventDefault();
    stopFollowing();
    const rect = canvas.getBoundingClientRect();
    const x = Math.max(0, ev.clientX - rect.left - GUTTER);
    const at = state.t0 + (x / plotWidth()) * (state.t1 - state.t0);
    const factor = Math.exp(ev.deltaY * 0.002);
    setRange(at - (at - state.t0) * factor, at + (state.t1 - at) * factor);
  },
  { passive: false },
);

let drag = null;
canvas.addEventListener("mousedown", (ev) => {
  drag = { x: ev.clientX, t0: state.t0, t1: state.t1 };
  canvas.classList.add("dragging");
});
window.addEventListener("mouseup", () => {
  drag = null;
  canvas.classList.remove("dragging");
});
window.addEventListener("mousemove", (ev) => {
  if (drag) {
    stopFollowing();
    const dt = ((ev.clientX - drag.x) / plotWidth()) * (drag.t1 - drag.t0);
    setRange(drag.t0 - dt, drag.t1 - dt);
  }
  const rect = canvas.getBoundingClientRect();
  const bar = barAt(ev.clientX - rect.left, ev.clientY - rect.top);
  if (bar && !drag) {
    tooltip.textContent =
      bar.name + "\nduration: " + formatDuration(bar.dur) + "\ncore: " + (bar.core < 0 ? "unknown" : bar.core) +
      "\nthread: " + bar.thread;
    tooltip.style.left = ev.clientX + 12 + "px";
    tooltip.style.top = ev.clientY + 12 + "px";
    tooltip.hidden = false;
  } else {
    tooltip.hidden = true;
  }
});
document.getElementById("fit").addEventListener("click", () => {
  stopFollowing();
  fit();
});
follow.addEventListener("change", () => {
  if (follow.checked) followLatest();
});
window.addEventListener("resize", () => (state.needsDraw = true));

// For tests and the console: what the page shows.
window.profilerView = {
  drawnBars: () => state.drawn.map((b) => ({ ...b })),
  // Every loaded scope called `name`, drawn or not: [{name, ts, dur, core, thread}] by start time.
  find: (name) =>
    sortedThreads()
      .flatMap((t) => t.bars.filter((b) => b.name === name).map((b) => ({ ...b, thread: t.name })))
      .sort((a, b) => a.ts - b.ts),
  range: () => [state.t0, state.t1],
  setRange,
  threads: () => sortedThreads().map((t) => ({ name: t.name, scopes: t.bars.length, depths: t.depths })),
  status: () => state.status,
};

poll();
frameLoop();
