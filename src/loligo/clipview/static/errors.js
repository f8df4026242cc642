// The error panel: a heat map with one column per sample and one row per bone, its colour scale with the bound
// marked, and the largest error over the bones at every sample as a curve. Hovering either picks a sample.

const OVER = [255, 48, 48];
// Dark blue through teal and green to yellow: readable on the dark page, yellow just under the bound.
const STOPS = [[13, 8, 135], [35, 95, 160], [30, 160, 140], [120, 200, 80], [250, 230, 40]];

function colorOf(value, bound) {
  if (value > bound) return OVER;
  const x = Math.min(Math.max(value / bound, 0), 1) * (STOPS.length - 1);
  const i = Math.min(Math.floor(x), STOPS.length - 2), u = x - i;
  return STOPS[i].map((c, k) => Math.round(c + u * (STOPS[i + 1][k] - c)));
}

const cm = metres => `${(metres * 100).toPrecision(4)} cm`;

export class ErrorPanel {
  constructor(onPick) {
    this.heat = document.getElementById('heatmap');
    this.overlay = document.getElementById('heatmap-overlay');
    this.curve = document.getElementById('curve');
    this.tooltip = document.getElementById('tooltip');
    this.onPick = onPick;
    this.frame = 0;
    for (const canvas of [this.overlay, this.curve]) {
      canvas.addEventListener('mousemove', e => this._hover(e, canvas));
      canvas.addEventListener('mouseleave', () => { this.tooltip.hidden = true; this.onPick(null); });
    }
  }

  // errors: Float32Array (samples x bones), row-major by sample; bound in metres (null: scale to the maximum).
  setClip(meta, errors) {
    this.meta = meta;
    this.errors = errors;
    const section = document.getElementById('errors');
    section.hidden = !errors;
    if (!errors) return;
    const samples = meta.samples, bones = meta.parents.length;
    this.samples = samples;
    this.bones = bones;
    this.max = 0;
    this.maxSample = 0;
    this.maxBone = 0;
    this.perSample = new Float32Array(samples);
    for (let s = 0; s < samples; s++) {
      let m = 0;
      for (let b = 0; b < bones; b++) {
        const e = errors[s * bones + b];
        if (e > m) m = e;
        if (e > this.max) { this.max = e; this.maxSample = s; this.maxBone = b; }
      }
      this.perSample[s] = m;
    }
    this.bound = meta.error.bound_m;
    this.scale = this.bound ?? Math.max(this.max, 1e-12);
    this._drawHeat();
    this._drawLegend();
    const worst = meta.bone_names[meta.error.worst_bone];
    document.getElementById('error-caption').textContent =
      `max ${cm(this.max)} (${worst}, sample ${meta.error.worst_sample}), p99 ${cm(meta.error.p99_m)}` +
      (this.bound ? `, bound ${cm(this.bound)}` : ', no object-space bound (bitsquid profile)') +
      `, shell ${cm(meta.error.shell_m)}`;
  }

  _drawHeat() {
    this.heat.width = this.samples;
    this.heat.height = this.bones;
    const ctx = this.heat.getContext('2d');
    const image = ctx.createImageData(this.samples, this.bones);
    for (let s = 0; s < this.samples; s++) {
      for (let b = 0; b < this.bones; b++) {
        const [r, g, bl] = colorOf(this.errors[s * this.bones + b], this.scale);
        const o = (b * this.samples + s) * 4;
        image.data[o] = r; image.data[o + 1] = g; image.data[o + 2] = bl; image.data[o + 3] = 255;
      }
    }
    ctx.putImageData(image, 0, 0);
    this.heat.style.height = `${Math.min(Math.max(this.bones * 6, 90), 240)}px`;
  }

  _drawLegend() {
    const legend = document.getElementById('heat-legend');
    legend.replaceChildren();
    const bar = document.createElement('canvas');
    bar.width = 260;
    bar.height = 12;
    const ctx = bar.getContext('2d');
    const top = Math.max(this.scale * 1.25, this.max);
    for (let x = 0; x < bar.width; x++) {
      ctx.fillStyle = `rgb(${colorOf((x / bar.width) * top, this.scale).join(',')})`;
      ctx.fillRect(x, 0, 1, 12);
    }
    ctx.fillStyle = '#fff';
    ctx.fillRect(Math.round((this.scale / top) * bar.width) - 1, 0, 2, 12);
    const label = text => Object.assign(document.createElement('span'), { textContent: text });
    legend.append(label('0'), bar, label(`${cm(top)}; white mark: ${this.bound ? 'the bound ' + cm(this.bound) : 'the max'}; red: over it`));
  }

  // The playhead and the worst bone's row on the heat map, the curve with its bound line.
  draw(frame, hoveredBone) {
    if (!this.errors) return;
    this.frame = frame;
    this._drawOverlay(frame, hoveredBone);
    this._drawCurve(frame);
  }

  _fit(canvas) {
    const dpr = window.devicePixelRatio, w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== Math.round(w * dpr)) canvas.width = Math.round(w * dpr);
    if (canvas.height !== Math.round(h * dpr)) canvas.height = Math.round(h * dpr);
    const ctx = canvas.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    return [ctx, w, h];
  }

  _drawOverlay(frame, hoveredBone) {
    const [ctx, w, h] = this._fit(this.overlay);
    const rowH = h / this.bones;
    ctx.strokeStyle = '#ff3030';
    ctx.lineWidth = 1.5;
    ctx.strokeRect(0.75, this.meta.error.worst_bone * rowH, w - 1.5, rowH);
    if (hoveredBone != null && hoveredBone >= 0) {
      ctx.strokeStyle = '#fff35c';
      ctx.strokeRect(0.75, hoveredBone * rowH, w - 1.5, rowH);
    }
    const x = ((frame + 0.5) / this.samples) * w;
    ctx.fillStyle = '#fff';
    ctx.fillRect(x - 0.75, 0, 1.5, h);
  }

  _drawCurve(frame) {
    const [ctx, w, h] = this._fit(this.curve);
    const top = Math.max(this.scale, this.max) * 1.15;
    const y = v => h - 4 - (v / top) * (h - 8);
    ctx.fillStyle = '#1f2229';
    ctx.fillRect(0, 0, w, h);
    ctx.strokeStyle = '#ffa043';
    ctx.lineWidth = 1;
    ctx.beginPath();
    // One point per pixel column: the largest error of the samples that fall in it.
    for (let px = 0; px < w; px++) {
      const s0 = Math.floor((px / w) * this.samples), s1 = Math.max(s0 + 1, Math.floor(((px + 1) / w) * this.samples));
      let m = 0;
      for (let s = s0; s < s1 && s < this.samples; s++) m = Math.max(m, this.perSample[s]);
      if (px === 0) ctx.moveTo(px, y(m)); else ctx.lineTo(px, y(m));
    }
    ctx.stroke();
    if (this.bound) {
      ctx.strokeStyle = '#fff';
      ctx.setLineDash([5, 4]);
      ctx.beginPath();
      ctx.moveTo(0, y(this.bound));
      ctx.lineTo(w, y(this.bound));
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = '#fff';
      ctx.textAlign = 'right';
      ctx.fillText(`bound ${cm(this.bound)}`, w - 6, y(this.bound) - 4);
      ctx.textAlign = 'left';
    }
    ctx.fillStyle = '#8a93a3';
    ctx.fillText(`max error over the bones (peak ${cm(this.max)})`, 6, 12);
    ctx.fillStyle = '#fff';
    ctx.fillRect(((frame + 0.5) / this.samples) * w - 0.75, 0, 1.5, h);
  }

  _hover(event, canvas) {
    const box = canvas.getBoundingClientRect();
    const sample = Math.min(this.samples - 1, Math.max(0, Math.floor(((event.clientX - box.left) / box.width) * this.samples)));
    const bone = canvas === this.overlay
      ? Math.min(this.bones - 1, Math.max(0, Math.floor(((event.clientY - box.top) / box.height) * this.bones)))
      : -1;
    const e = bone >= 0 ? this.errors[sample * this.bones + bone] : this.perSample[sample];
    const name = bone >= 0 ? this.meta.bone_names[bone] : 'largest over the bones';
    this.tooltip.textContent = `${name}\nsample ${sample} (${(sample / this.meta.sample_rate).toFixed(3)} s)\nerror ${cm(e)}`;
    this.tooltip.style.left = `${event.clientX + 14}px`;
    this.tooltip.style.top = `${event.clientY + 14}px`;
    this.tooltip.hidden = false;
    this.onPick({ sample, bone });
  }

  // What the tests read: the heat map's size and the largest value it was drawn from.
  summary() {
    if (!this.errors) return null;
    return { columns: this.heat.width, rows: this.heat.height, max: this.max, maxSample: this.maxSample, maxBone: this.maxBone };
  }
}
