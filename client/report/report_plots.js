// A channel's plots: signal, residual, velocity and acceleration over the zoomed frames, and
// the strip of the whole clip; brushing zooms, a click moves the playback. The samples are
// decimated to the pixels: each pixel column draws its first, lowest, highest and last sample,
// so no spike is lost however long the clip; a zoom redraws from the samples.

// ---- Plots. ----
let selected = null;                       // The channel shown.
let series = null;                         // Its arrays.
let range = [0, Math.max(1, frames - 1)];  // The visible frames.
const rangeLabel = document.getElementById('range-label');
const plotDefs = [
  {
    id: 'plot-signal',
    title: 'signal',
    lines: () => [['raw', series.raw], ['smoothed', series.smooth]],
    unit: (u) => u
  },
  {
    id: 'plot-residual',
    title: 'residual (smoothed - raw)',
    lines: () => [['residual', series.residual]],
    unit: (u) => u
  },
  {
    id: 'plot-velocity',
    title: 'velocity',
    lines: () => [['raw', series.velRaw], ['smoothed', series.velSmooth]],
    unit: (u) => u + '/s'
  },
  {
    id: 'plot-acceleration',
    title: 'acceleration',
    lines: () => [['raw', series.accRaw], ['smoothed', series.accSmooth]],
    unit: (u) => u + '/s\u00b2'
  },
];
const margin = {
  left: 64,
  right: 10,
  top: 18,
  bottom: 20
};

function niceTicks(lo, hi, count) {
  const span = hi - lo;
  if (!(span > 0) || !Number.isFinite(span)) return [lo];
  const raw = span / count;
  const magnitude = Math.pow(10, Math.floor(Math.log10(raw)));
  const n = raw / magnitude;
  const step = (n < 1.5 ? 1 : n < 3 ? 2 : n < 7 ? 5 : 10) * magnitude;
  const out = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step)
    out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return out;
}
function label(v) {
  return general4(v);
}

// The visible samples' extent, over every line.
function extent(lines, i0, i1) {
  let lo = Infinity, hi = -Infinity;
  for (const [, y] of lines) {
    for (let i = i0; i <= i1; i++) {
      const v = y[i];
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
  }
  if (!(hi >= lo)) return [-1, 1];
  if (hi === lo) return [lo - 1, hi + 1];
  const pad = (hi - lo) * 0.06;
  return [lo - pad, hi + pad];
}

// y over frames [x0, x1]: every sample when there are fewer than two a pixel, else per pixel
// column its first, lowest, highest and last sample.
function drawLine(ctx, y, x0, x1, toX, toY, pixels) {
  const i0 = Math.max(0, Math.floor(x0)), i1 = Math.min(y.length - 1, Math.ceil(x1));
  ctx.beginPath();
  let pen = false;
  if (i1 - i0 + 1 <= 2 * pixels) {
    for (let i = i0; i <= i1; i++) {
      const v = y[i];
      if (v !== v) {
        pen = false;
        continue;
      }
      if (pen)
        ctx.lineTo(toX(i), toY(v));
      else
        ctx.moveTo(toX(i), toY(v));
      pen = true;
    }
  } else {
    const perPixel = (i1 - i0 + 1) / pixels;
    for (let p = 0; p < pixels; p++) {
      const a = i0 + Math.floor(p * perPixel),
            b = Math.min(i1 + 1, i0 + Math.floor((p + 1) * perPixel));
      let first = NaN, last = NaN, lo = Infinity, hi = -Infinity, broken = false;
      for (let i = a; i < b; i++) {
        const v = y[i];
        if (v !== v) {
          broken = true;
          continue;
        }
        if (first !== first) first = v;
        last = v;
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
      if (first !== first) {
        pen = false;
        continue;
      }
      const x = toX((a + b - 1) / 2);
      if (pen && !broken)
        ctx.lineTo(x, toY(first));
      else
        ctx.moveTo(x, toY(first));
      ctx.lineTo(x, toY(lo));
      ctx.lineTo(x, toY(hi));
      ctx.lineTo(x, toY(last));
      pen = true;
    }
  }
  ctx.stroke();
}

// A gap's frames shaded, orange where the output has values there, grey where not; named
// when there is room.
function drawGaps(ctx, toX, top, height, x0, x1, labels) {
  for (const [first, count, filled] of selected.gaps) {
    if (first + count - 1 < x0 - 1 || first > x1 + 1) continue;
    const a = toX(first - 0.5), b = toX(first + count - 0.5);
    ctx.fillStyle = filled ? 'rgba(255,160,0,0.22)' : 'rgba(120,120,120,0.25)';
    ctx.fillRect(a, top, Math.max(1, b - a), height);
    if (labels && b - a >= 60) {
      ctx.fillStyle = filled ? '#a05a00' : '#555a61';
      ctx.font = '10px system-ui, sans-serif';
      ctx.textAlign = 'center';
      ctx.textBaseline = 'bottom';
      ctx.fillText(filled ? 'gap, filled' : 'gap, not filled', (a + b) / 2, top + height - 2);
    }
  }
}

function drawPlot(def) {
  const canvas = document.getElementById(def.id);
  const {ctx, w, h} = sizeCanvas(canvas);
  ctx.clearRect(0, 0, w, h);
  if (!series) return;
  const lines = def.lines();
  const [x0, x1] = range;
  const pw = w - margin.left - margin.right, ph = h - margin.top - margin.bottom;
  const i0 = Math.max(0, Math.floor(x0)), i1 = Math.min(frames - 1, Math.ceil(x1));
  // The y range: every line's, or the smoothed one's alone (where raw noise would flatten it).
  const scaled = scaleToSmoothed.checked && lines.length > 1 ? lines.slice(1) : lines;
  const [y0, y1] = extent(scaled, i0, i1);
  const toX = (f) => margin.left + (f - x0) / Math.max(1e-9, x1 - x0) * pw;
  const toY = (v) => margin.top + (1 - (v - y0) / (y1 - y0)) * ph;
  ctx.save();
  ctx.beginPath();
  ctx.rect(margin.left, margin.top, pw, ph);
  ctx.clip();
  drawGaps(ctx, toX, margin.top, ph, x0, x1, def.id === 'plot-signal');
  ctx.strokeStyle = '#e6e8eb';
  ctx.lineWidth = 1;
  for (const t of niceTicks(y0, y1, 4)) {
    ctx.beginPath();
    ctx.moveTo(margin.left, toY(t));
    ctx.lineTo(w - margin.right, toY(t));
    ctx.stroke();
  }
  lines.forEach(([name, y]) => {
    ctx.strokeStyle = name === 'raw' ? getCss('--raw') : getCss('--smooth');
    ctx.lineWidth = name === 'raw' ? 1 : 1.5;
    drawLine(ctx, y, x0, x1, toX, toY, Math.max(1, Math.floor(pw)));
  });
  if (frame >= x0 && frame <= x1) {
    ctx.strokeStyle = 'rgba(214,39,40,0.6)';
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(toX(frame), margin.top);
    ctx.lineTo(toX(frame), margin.top + ph);
    ctx.stroke();
  }
  ctx.restore();
  ctx.fillStyle = '#4a4f57';
  ctx.font = '11px system-ui, sans-serif';
  ctx.textAlign = 'right';
  ctx.textBaseline = 'middle';
  for (const t of niceTicks(y0, y1, 4)) ctx.fillText(label(t), margin.left - 6, toY(t));
  ctx.textAlign = 'center';
  ctx.textBaseline = 'top';
  for (const t of niceTicks(x0 / rate, x1 / rate, 8)) {
    const x = toX(t * rate);
    if (x >= margin.left && x <= w - margin.right)
      ctx.fillText(label(t) + ' s', x, margin.top + ph + 4);
  }
  ctx.textAlign = 'left';
  ctx.textBaseline = 'top';
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillText(
      def.title + ' (' + def.unit(unitOf(selected)) + ')' + (def.note ? def.note() : ''),
      margin.left, 2);
  ctx.strokeStyle = '#c9ccd1';
  ctx.strokeRect(margin.left, margin.top, pw, ph);
}
plotDefs[2].note = () => series.fitVelocity ?
    ': raw by central differences, smoothed the fit\'s derivative' :
    ': central differences';
plotDefs[3].note = () => series.fitAcceleration ?
    ': raw by central differences, smoothed the fit\'s derivative' :
    ': central differences';

const overview = document.getElementById('overview');
function drawOverview() {
  const {ctx, w, h} = sizeCanvas(overview);
  ctx.clearRect(0, 0, w, h);
  if (!series) return;
  const pw = w - margin.left - margin.right;
  const toX = (f) => margin.left + f / Math.max(1, frames - 1) * pw;
  const [y0, y1] = extent([['raw', series.raw], ['smoothed', series.smooth]], 0, frames - 1);
  const toY = (v) => 4 + (1 - (v - y0) / (y1 - y0)) * (h - 8);
  drawGaps(ctx, toX, 0, h, 0, frames - 1);
  ctx.strokeStyle = getCss('--raw');
  ctx.lineWidth = 1;
  drawLine(ctx, series.raw, 0, frames - 1, toX, toY, Math.floor(pw));
  ctx.strokeStyle = getCss('--smooth');
  drawLine(ctx, series.smooth, 0, frames - 1, toX, toY, Math.floor(pw));
  ctx.fillStyle = 'rgba(31,111,209,0.12)';
  ctx.strokeStyle = getCss('--smooth');
  const a = toX(range[0]), b = toX(range[1]);
  ctx.fillRect(a, 0, Math.max(2, b - a), h);
  ctx.strokeRect(a, 0.5, Math.max(2, b - a), h - 1);
  if (brush && brush.canvas === overview) {
    ctx.fillStyle = 'rgba(214,39,40,0.15)';
    ctx.fillRect(Math.min(brush.x0, brush.x1), 0, Math.abs(brush.x1 - brush.x0), h);
  }
}

function drawPlots() {
  drawOverview();
  for (const def of plotDefs) drawPlot(def);
  if (brush && brush.canvas !== overview) {
    const {ctx, h} = sizeCanvas(brush.canvas);
    ctx.fillStyle = 'rgba(214,39,40,0.15)';
    ctx.fillRect(Math.min(brush.x0, brush.x1), 0, Math.abs(brush.x1 - brush.x0), h);
  }
  const a = Math.round(range[0]), b = Math.round(range[1]);
  rangeLabel.textContent = 'frames ' + (a + 1) + '-' + (b + 1) + ' of ' + frames + ' (' +
      (a / rate).toFixed(2) + '-' + (b / rate).toFixed(2) + ' s)';
  rangeLabel.dataset.first = String(a);
  rangeLabel.dataset.last = String(b);
}

function setRange(a, b) {
  const last = Math.max(1, frames - 1);
  a = Math.max(0, Math.min(last, a));
  b = Math.max(0, Math.min(last, b));
  if (b - a < 4) {
    const mid = (a + b) / 2;
    a = Math.max(0, mid - 2);
    b = Math.min(last, mid + 2);
  }
  range = [a, b];
  drawPlots();
}
document.getElementById('reset-zoom').addEventListener('click', () => setRange(0, frames - 1));

const scaleToSmoothed = document.getElementById('scale-smoothed');
scaleToSmoothed.addEventListener('change', () => drawPlots());

// Under the pointer: the frame, and each plot's values there (the samples, not the drawing's).
const readout = document.getElementById('readout');
function showReadout(f) {
  if (!series || !(f >= 0 && f < frames)) {
    readout.textContent = '';
    return;
  }
  const i = Math.round(f), unit = unitOf(selected), g = general4;
  readout.dataset.frame = String(i);
  readout.textContent = 'frame ' + (i + 1) + ' (' + (i / rate).toFixed(3) + ' s): raw ' +
      g(series.raw[i]) + ', smoothed ' + g(series.smooth[i]) + ', residual ' +
      g(series.residual[i]) + ' ' + unit + '; velocity ' + g(series.velRaw[i]) + ' / ' +
      g(series.velSmooth[i]) + ' ' + unit + '/s; acceleration ' + g(series.accRaw[i]) + ' / ' +
      g(series.accSmooth[i]) + ' ' + unit + '/s\u00b2 (raw / smoothed)';
}

// Drag across a plot or the strip: zoom to what was brushed. A click: move the playback there.
let brush = null;
function frameAt(canvas, x) {
  const pw = canvas.clientWidth - margin.left - margin.right;
  const t = (x - margin.left) / pw;
  return canvas === overview ? t * (frames - 1) : range[0] + t * (range[1] - range[0]);
}
for (const canvas of [overview, ...plotDefs.map((d) => document.getElementById(d.id))]) {
  canvas.addEventListener('pointerdown', (e) => {
    const x = e.clientX - canvas.getBoundingClientRect().left;
    brush = {canvas, x0: x, x1: x};
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', (e) => {
    const x = e.clientX - canvas.getBoundingClientRect().left;
    showReadout(frameAt(canvas, x));
    if (!brush || brush.canvas !== canvas) return;
    brush.x1 = x;
    drawPlots();
  });
  canvas.addEventListener('pointerup', () => {
    if (!brush || brush.canvas !== canvas) return;
    const b = brush;
    brush = null;
    const f0 = frameAt(canvas, Math.min(b.x0, b.x1)), f1 = frameAt(canvas, Math.max(b.x0, b.x1));
    if (Math.abs(b.x1 - b.x0) >= 4)
      setRange(f0, f1);
    else
      setFrame(f0);
  });
  canvas.addEventListener('dblclick', () => setRange(0, frames - 1));
}

const channelSelect = document.getElementById('channel-select');
function selectChannel(name) {
  const ch = byName.get(name);
  if (!ch) return false;
  selected = ch;
  const raw = column('raw', ch.column), smooth = column('smooth', ch.column);
  const residual = new Float32Array(raw.length);
  for (let i = 0; i < raw.length; i++) residual[i] = smooth[i] - raw[i];
  // The fit's derivatives where it has them (a rotation group's channels have none: NaN).
  const finite = (y) => y && y.some((v) => v === v);
  const vel =
      meta.fitDerivatives && finite(column('vel', ch.column)) ? column('vel', ch.column) : null;
  const acc =
      meta.fitDerivatives && finite(column('acc', ch.column)) ? column('acc', ch.column) : null;
  const velRaw = differentiate(raw);
  const velSmooth = vel || differentiate(smooth);
  series = {
    raw,
    smooth,
    residual,
    velRaw,
    velSmooth,
    accRaw: differentiate(velRaw),
    accSmooth: acc || differentiate(differentiate(smooth)),
    fitVelocity: !!vel,
    fitAcceleration: !!acc
  };
  channelSelect.value = name;
  const r = results[ch.result];
  const m = r.metrics;
  const chosen = ch.chosen.filter(([, v]) => v !== '-').map(([k, v]) => k + ' ' + v).join(', ');
  document.getElementById('channel-info').textContent = (r.filter ? r.filter + ': ' : '') +
      '%SM1 ' + fixed2(num(m.pct_sm1)) + ', %SM2 ' + fixed2(num(m.pct_sm2)) + ', RMS deviation ' +
      general4(num(m.rms_deviation)) + ' ' + unitOf(ch) + (m.needs_review ? ', needs review' : '') +
      (chosen ? '; ' + chosen : '') + (ch.gapsText ? '; gaps ' + ch.gapsText : '');
  document.querySelectorAll('#summary-table tbody tr').forEach((tr) => {
    tr.classList.toggle('selected', tr.dataset.channel === name);
  });
  drawPlots();
  return true;
}
channelSelect.addEventListener('change', () => selectChannel(channelSelect.value));
