// The page's data: the meta JSON (report_page.cc), the float32 columns, the review flags.

const meta = JSON.parse(document.getElementById('meta').textContent);
const summary = meta.summary;
const rate = meta.frameRate;
const frames = meta.frames;
const results = summary.results || [];
const rotations = summary.rotations || [];

// ---- Samples: float32 columns, base64 in the page, decoded once when first used. ----
const columns = new Map();
function column(kind, c) {
  const key = kind + '-' + c;
  if (columns.has(key)) return columns.get(key);
  const element = document.getElementById(key);
  let values = null;
  if (element) {
    const text = atob(element.textContent.trim());
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
    values = new Float32Array(bytes.buffer);
  }
  columns.set(key, values);
  return values;
}

// Central differences per second (one-sided at the ends); NaN where a sample is missing.
function differentiate(y) {
  const n = y.length;
  const d = new Float32Array(n);
  for (let i = 0; i < n; i++) {
    const a = i > 0 ? i - 1 : i, b = i + 1 < n ? i + 1 : i;
    d[i] = b > a ? (y[b] - y[a]) * rate / (b - a) : NaN;
  }
  return d;
}

// Absent when the server knew only the RMS (smoothd.proto, ChannelMetrics).
function maxDeviation(m) {
  return 'max_abs_deviation' in m ? num(m.max_abs_deviation) : NaN;
}

// ---- Channels and their review flags. ----
const channels = meta.channels;  // The per-channel views' channels, in the summary's order.
const byName = new Map(channels.map((ch) => [ch.name, ch]));
const reviewColumns = new Set();
results.forEach((r) => {
  if (r.metrics && r.metrics.needs_review) {
    const c = meta.columns.indexOf(r.name);
    if (c >= 0) reviewColumns.add(c);
  }
});
rotations.forEach((g) => {
  if (g.metrics && g.metrics.needs_review) {
    g.channels.forEach((name) => {
      const c = meta.columns.indexOf(name);
      if (c >= 0) reviewColumns.add(c);
    });
  }
});
function unitOf(ch) {
  if (ch.kind === 'rotation') return 'deg';
  if (ch.kind === 'position') return meta.lengthUnit || 'units';
  return 'units';
}

document.getElementById('subtitle').textContent = meta.original + ' vs ' + meta.smoothed + ': ' +
    frames + ' frames at ' + rate + ' Hz (' + (frames / rate).toFixed(2) + ' s), ' +
    meta.columns.length + ' channels; ' + meta.madeBy + '.';
