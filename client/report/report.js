// smoothd's report page (client/report/report_page.h): the motion played back, each channel's
// plots and the summary table, from the page's own data (no network). Plots draw the samples
// decimated to the pixels: each pixel column draws its first, lowest, highest and last sample,
// so no spike is lost however long the clip; a zoom redraws from the samples.
"use strict";
(function () {
  const meta = JSON.parse(document.getElementById("meta").textContent);
  const summary = meta.summary;
  const rate = meta.frameRate;
  const frames = meta.frames;
  const results = summary.results || [];
  const rotations = summary.rotations || [];

  // ---- Samples: float32 columns, base64 in the page, decoded once when first used. ----
  const columns = new Map();
  function column(kind, c) {
    const key = kind + "-" + c;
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

  // ---- Numbers as smoothctl prints them: %.2f and %.4g. ----
  function num(v) {
    return typeof v === "number" ? v : v === "NaN" ? NaN : v === "Infinity" ? Infinity :
      v === "-Infinity" ? -Infinity : Number(v);
  }
  // C's printf rounds the double's exact decimal value, ties to even; JavaScript's toFixed
  // and toPrecision round ties up. Both from the exact digits (toFixed(100) is exact for
  // |v| < 1e21 down to ~1e-40, beyond any value a tie could matter for here).
  function exactDigits(a) {
    const [whole, fraction] = a.toFixed(100).split(".");
    return { digits: whole + fraction, point: whole.length };
  }
  // The digit string rounded to its first `keep` digits, ties to even: [digits, carried].
  function roundDigits(digits, keep) {
    if (keep < 0) return ["", false];
    const rest = digits.slice(keep);
    let head = digits.slice(0, keep).split("").map(Number);
    const up = rest[0] > "5" || (rest[0] === "5" && (/[1-9]/.test(rest.slice(1)) ||
      (head.length > 0 && head[head.length - 1] % 2 === 1)));
    let carried = false;
    if (up) {
      let i = head.length - 1;
      while (i >= 0 && head[i] === 9) head[i--] = 0;
      if (i >= 0) head[i] += 1; else { head.unshift(1); carried = true; }
    }
    return [head.join(""), carried];
  }
  function fixed2(v) {  // printf("%.2f")
    if (!Number.isFinite(v)) return Number.isNaN(v) ? "nan" : v > 0 ? "inf" : "-inf";
    const a = Math.abs(v);
    if (a >= 1e21) return v.toFixed(2);
    const { digits, point } = exactDigits(a);
    let [head] = roundDigits(digits, point + 2);
    head = head.padStart(3, "0");
    const body = head.slice(0, head.length - 2).replace(/^0+(?=\d)/, "") + "." + head.slice(-2);
    return (v < 0 || Object.is(v, -0) ? "-" : "") + body;
  }
  function general4(v) {  // printf("%.4g")
    if (!Number.isFinite(v)) return Number.isNaN(v) ? "nan" : v > 0 ? "inf" : "-inf";
    if (v === 0) return Object.is(v, -0) ? "-0" : "0";
    const a = Math.abs(v);
    const sign = v < 0 ? "-" : "";
    if (a >= 1e21 || a < 1e-40) return sign + a.toPrecision(4);
    const { digits, point } = exactDigits(a);
    const first = digits.search(/[1-9]/);
    const [head, carried] = roundDigits(digits, first + 4);
    const exponent = point + (carried ? 1 : 0) - head.search(/[1-9]/) - 1;
    const significant = head.slice(head.search(/[1-9]/)).slice(0, 4).padEnd(4, "0");
    const strip = (s) => (s.includes(".") ? s.replace(/0+$/, "").replace(/\.$/, "") : s);
    if (exponent < -4 || exponent >= 4) {
      const mantissa = strip(significant[0] + "." + significant.slice(1));
      const e = Math.abs(exponent);
      return sign + mantissa + "e" + (exponent < 0 ? "-" : "+") + (e < 10 ? "0" + e : String(e));
    }
    let body;
    if (exponent >= 0) {
      body = significant.slice(0, exponent + 1) + "." + significant.slice(exponent + 1);
    } else {
      body = "0." + "0".repeat(-exponent - 1) + significant;
    }
    return sign + strip(body);
  }

  // Absent when the server knew only the RMS (smoothd.proto, ChannelMetrics).
  function maxDeviation(m) { return "max_abs_deviation" in m ? num(m.max_abs_deviation) : NaN; }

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
    if (ch.kind === "rotation") return "deg";
    if (ch.kind === "position") return meta.lengthUnit || "units";
    return "units";
  }

  document.getElementById("subtitle").textContent =
    meta.original + " vs " + meta.smoothed + ": " + frames + " frames at " + rate + " Hz (" +
    (frames / rate).toFixed(2) + " s), " + meta.columns.length + " channels; " + meta.madeBy + ".";

  // ---- The figure: forward kinematics (client/formats/figure.h states the rule). ----
  const figure = meta.figure;
  const nodes = figure.nodes;
  function multiply(a, b) {
    const m = new Array(9);
    for (let r = 0; r < 3; r++) {
      for (let c = 0; c < 3; c++) {
        m[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
      }
    }
    return m;
  }
  function axisRotation(axis, angle) {
    const c = Math.cos(angle), s = Math.sin(angle);
    if (axis === 0) return [1, 0, 0, 0, c, -s, 0, s, c];
    if (axis === 1) return [c, 0, s, 0, 1, 0, -s, 0, c];
    return [c, -s, 0, s, c, 0, 0, 0, 1];
  }
  function apply(m, v) {
    return [m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
      m[6] * v[0] + m[7] * v[1] + m[8] * v[2]];
  }
  const identity = [1, 0, 0, 0, 1, 0, 0, 0, 1];
  // Every node's origin at `frame` from the columns of `kind` ("raw" or "smooth").
  function positions(frame, kind) {
    const rotation = [], origin = [];
    for (let i = 0; i < nodes.length; i++) {
      const n = nodes[i];
      const parentR = n.parent >= 0 ? rotation[n.parent] : identity;
      const parentP = n.parent >= 0 ? origin[n.parent] : [0, 0, 0];
      let r = multiply(parentR, n.pre);
      for (const [c, axis, scale] of n.rot) {
        r = multiply(r, axisRotation(axis, column(kind, c)[frame] * scale));
      }
      r = multiply(r, n.post);
      const t = [0, 0, 0];
      for (const [c, axis, scale] of n.trans) t[axis] += column(kind, c)[frame] * scale;
      const moved = apply(parentR, t);
      const offset = apply(figure.ownFrame ? r : parentR, n.offset);
      rotation.push(r);
      origin.push([parentP[0] + moved[0] + offset[0], parentP[1] + moved[1] + offset[1],
        parentP[2] + moved[2] + offset[2]]);
    }
    return origin;
  }
  const nodeReview = nodes.map((n) => n.rot.concat(n.trans).some(([c]) => reviewColumns.has(c)));

  // ---- Playback. ----
  const stage = document.getElementById("stage");
  const slider = document.getElementById("frame");
  const playButton = document.getElementById("play");
  const speed = document.getElementById("speed");
  const layout = document.getElementById("layout");
  const follow = document.getElementById("follow");
  let frame = 0, playing = false, framePosition = 0, lastTime = null;
  let yaw = 0.6, pitch = 0.25;
  slider.max = String(Math.max(0, frames - 1));
  follow.checked = figure.kind === "skeleton";

  // A vertical-up frame: y up stays; z up turns -90 degrees about x.
  function upright(p) { return figure.up === 2 ? [p[0], p[2], -p[1]] : p; }
  function view(p) { return project(upright(p)); }
  function project(q) {
    const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
    const x = cy * q[0] + sy * q[2];
    const z = -sy * q[0] + cy * q[2];
    return [x, cp * q[1] - sp * z];
  }
  // The bounds of the motion, from up to 400 frames of the original: the fixed camera's frame.
  function bounds(sampleFrames, kind) {
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (const f of sampleFrames) {
      for (const p of positions(f, kind)) {
        const q = upright(p);
        for (let k = 0; k < 3; k++) {
          if (Number.isFinite(q[k])) { lo[k] = Math.min(lo[k], q[k]); hi[k] = Math.max(hi[k], q[k]); }
        }
      }
    }
    return { lo, hi };
  }
  let motionBounds = null, figureSize = 0;  // The whole motion's box; the figure's largest.
  if (figure.kind !== "none" && frames > 0) {
    const step = Math.max(1, Math.floor(frames / 400));
    for (let f = 0; f < frames; f += step) {
      const b = bounds([f], "raw");
      figureSize = Math.max(figureSize, ...[0, 1, 2].map((k) => b.hi[k] - b.lo[k]).filter(Number.isFinite));
      motionBounds = motionBounds ? { lo: motionBounds.lo.map((v, k) => Math.min(v, b.lo[k])),
        hi: motionBounds.hi.map((v, k) => Math.max(v, b.hi[k])) } : b;
    }
    if (!(figureSize > 0)) figureSize = 1;
  }

  function sizeCanvas(canvas) {
    const ratio = window.devicePixelRatio || 1;
    const w = Math.max(100, canvas.clientWidth), h = Math.max(40, canvas.clientHeight);
    if (canvas.width !== Math.round(w * ratio) || canvas.height !== Math.round(h * ratio)) {
      canvas.width = Math.round(w * ratio);
      canvas.height = Math.round(h * ratio);
    }
    const ctx = canvas.getContext("2d");
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    return { ctx, w, h };
  }

  let drawnPoints = [], drawnIndex = [];  // The last drawing's points (CSS pixels), their nodes.
  function drawFigure(ctx, points, box, color, width, highlight, dot) {
    const [ox, oy, scale] = box;
    const screen = points.map((p) => {
      const v = view(p);
      return [ox + v[0] * scale, oy - v[1] * scale];
    });
    screen.forEach((s, i) => {
      if (Number.isFinite(s[0]) && Number.isFinite(s[1])) { drawnPoints.push(s); drawnIndex.push(i); }
    });
    ctx.lineCap = "round";
    for (let i = 0; i < nodes.length; i++) {
      const n = nodes[i], s = screen[i];
      if (!Number.isFinite(s[0]) || !Number.isFinite(s[1])) continue;
      const red = highlight && nodeReview[i];
      if (n.parent >= 0) {
        const p = screen[n.parent];
        if (Number.isFinite(p[0]) && Number.isFinite(p[1])) {
          ctx.strokeStyle = red ? getCss("--review") : color;
          ctx.lineWidth = width;
          ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(s[0], s[1]); ctx.stroke();
        }
      }
      const radius = figure.kind === "markers" ? (red ? dot + 1.5 : dot) : (red ? 4 : 0);
      if (radius > 0) {
        ctx.fillStyle = red ? getCss("--review") : color;
        ctx.beginPath(); ctx.arc(s[0], s[1], radius, 0, 2 * Math.PI); ctx.fill();
      }
    }
  }
  const cssCache = {};
  function getCss(name) {
    if (!(name in cssCache)) {
      cssCache[name] = getComputedStyle(document.documentElement).getPropertyValue(name).trim();
    }
    return cssCache[name];
  }

  function drawStage() {
    if (figure.kind === "none") return;
    const { ctx, w, h } = sizeCanvas(stage);
    ctx.clearRect(0, 0, w, h);
    drawnPoints = [];
    drawnIndex = [];
    const raw = positions(frame, "raw"), smooth = positions(frame, "smooth");
    // Fixed: the whole motion in view. Follow: the figure at its largest, centred on it now.
    let b = motionBounds;
    if (follow.checked) {
      const now = bounds([frame], "raw");
      if ([0, 1, 2].every((k) => Number.isFinite(now.lo[k]))) b = now;
    }
    const side = layout.value === "side";
    const panels = side ? 2 : 1;
    const pw = w / panels;
    const extent = follow.checked ? figureSize
      : Math.max(1e-9, ...[0, 1, 2].map((k) => b.hi[k] - b.lo[k]).filter(Number.isFinite));
    const scale = 0.85 * Math.min(pw, h) / extent;
    const center = project([0, 1, 2].map((k) => (b.lo[k] + b.hi[k]) / 2));
    for (let panel = 0; panel < panels; panel++) {
      const box = [pw * panel + pw / 2 - center[0] * scale, h / 2 + center[1] * scale, scale];
      if (!side || panel === 0) drawFigure(ctx, raw, box, side ? "#5d636b" : "rgba(138,143,152,0.75)", side ? 2.5 : 5, side, side ? 3 : 5);
      if (!side || panel === 1) drawFigure(ctx, smooth, box, getCss("--smooth"), 2, true, 3);
      if (side) {
        ctx.fillStyle = "#4a4f57";
        ctx.font = "12px system-ui, sans-serif";
        ctx.fillText(panel === 0 ? "original" : "smoothed", pw * panel + 10, 18);
      }
    }
  }

  const frameLabel = document.getElementById("frame-label");
  function setFrame(f) {
    frame = Math.max(0, Math.min(frames - 1, Math.round(f)));
    framePosition = frame;
    slider.value = String(frame);
    frameLabel.textContent = "frame " + (frame + 1) + " / " + frames + "  " + (frame / rate).toFixed(3) + " s";
    drawStage();
    drawPlots();
  }
  function tick(time) {
    if (!playing) { lastTime = null; return; }
    if (lastTime !== null) {
      framePosition += (time - lastTime) / 1000 * rate * Number(speed.value);
      if (framePosition >= frames) framePosition = 0;
      const f = Math.floor(framePosition);
      if (f !== frame) {
        const keep = framePosition;
        setFrame(f);
        framePosition = keep;
      }
    }
    lastTime = time;
    requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    playing = on && frames > 1;
    playButton.textContent = playing ? "Pause" : "Play";
    if (playing) requestAnimationFrame(tick);
  }
  playButton.addEventListener("click", () => setPlaying(!playing));
  slider.addEventListener("input", () => setFrame(Number(slider.value)));
  layout.addEventListener("change", drawStage);
  follow.addEventListener("change", drawStage);
  // Drag: turn the view. Click a joint or marker: plot its channel (one needing review first).
  let turning = null;
  stage.addEventListener("pointerdown", (e) => { turning = [e.clientX, e.clientY, yaw, pitch]; stage.setPointerCapture(e.pointerId); });
  stage.addEventListener("pointermove", (e) => {
    if (!turning) return;
    yaw = turning[2] + (e.clientX - turning[0]) * 0.01;
    pitch = Math.max(-1.5, Math.min(1.5, turning[3] + (e.clientY - turning[1]) * 0.01));
    drawStage();
  });
  stage.addEventListener("pointerup", (e) => {
    const moved = turning ? Math.hypot(e.clientX - turning[0], e.clientY - turning[1]) : 99;
    turning = null;
    if (moved < 4) pickNode(e.clientX - stage.getBoundingClientRect().left, e.clientY - stage.getBoundingClientRect().top);
  });
  function pickNode(x, y) {
    let best = -1, distance = 12;
    drawnPoints.forEach((p, i) => {
      const d = Math.hypot(p[0] - x, p[1] - y);
      if (d < distance) { distance = d; best = drawnIndex[i]; }
    });
    if (best < 0) return null;
    const own = nodes[best].rot.concat(nodes[best].trans).map(([c]) => meta.columns[c]).filter((n) => byName.has(n));
    const name = own.find((n) => reviewColumns.has(meta.columns.indexOf(n))) || own[0];
    document.getElementById("picked").textContent = nodes[best].name + (name ? ": " + name : ": no channel in this report");
    if (name) selectChannel(name);
    return nodes[best].name;
  }
  document.addEventListener("keydown", (e) => {
    const target = e.target.tagName;
    if (target === "SELECT" || (target === "INPUT" && e.target !== slider) || e.ctrlKey || e.metaKey || e.altKey) return;
    if (e.key === " ") { setPlaying(!playing); e.preventDefault(); }
    else if (e.target !== slider && (e.key === "ArrowRight" || e.key === "ArrowLeft")) {
      setFrame(frame + (e.key === "ArrowRight" ? 1 : -1) * (e.shiftKey ? 10 : 1));
      e.preventDefault();
    }
  });

  if (figure.kind === "none") {
    document.querySelectorAll("#playback-section > :not(h2)").forEach((e) => { e.hidden = true; });
    const note = document.getElementById("no-figure");
    note.hidden = false;
    note.textContent = "This file has no skeleton (BVH, ASF/AMC) or markers (position channels NAME.X, NAME.Y, NAME.Z) to play back.";
  } else {
    document.getElementById("review-legend").textContent =
      (figure.kind === "markers" ? "marker" : "joint") + " whose channels need review";
  }

  // ---- Plots. ----
  let selected = null;          // The channel shown.
  let series = null;            // Its arrays.
  let range = [0, Math.max(1, frames - 1)];  // The visible frames.
  const rangeLabel = document.getElementById("range-label");
  const plotDefs = [
    { id: "plot-signal", title: "signal", lines: () => [["raw", series.raw], ["smoothed", series.smooth]], unit: (u) => u },
    { id: "plot-residual", title: "residual (smoothed - raw)", lines: () => [["residual", series.residual]], unit: (u) => u },
    { id: "plot-velocity", title: "velocity", lines: () => [["raw", series.velRaw], ["smoothed", series.velSmooth]], unit: (u) => u + "/s" },
    { id: "plot-acceleration", title: "acceleration", lines: () => [["raw", series.accRaw], ["smoothed", series.accSmooth]], unit: (u) => u + "/s\u00b2" },
  ];
  const margin = { left: 64, right: 10, top: 18, bottom: 20 };

  function niceTicks(lo, hi, count) {
    const span = hi - lo;
    if (!(span > 0) || !Number.isFinite(span)) return [lo];
    const raw = span / count;
    const magnitude = Math.pow(10, Math.floor(Math.log10(raw)));
    const n = raw / magnitude;
    const step = (n < 1.5 ? 1 : n < 3 ? 2 : n < 7 ? 5 : 10) * magnitude;
    const out = [];
    for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
    return out;
  }
  function label(v) { return general4(v); }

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
        if (v !== v) { pen = false; continue; }
        if (pen) ctx.lineTo(toX(i), toY(v)); else ctx.moveTo(toX(i), toY(v));
        pen = true;
      }
    } else {
      const perPixel = (i1 - i0 + 1) / pixels;
      for (let p = 0; p < pixels; p++) {
        const a = i0 + Math.floor(p * perPixel), b = Math.min(i1 + 1, i0 + Math.floor((p + 1) * perPixel));
        let first = NaN, last = NaN, lo = Infinity, hi = -Infinity, broken = false;
        for (let i = a; i < b; i++) {
          const v = y[i];
          if (v !== v) { broken = true; continue; }
          if (first !== first) first = v;
          last = v;
          if (v < lo) lo = v;
          if (v > hi) hi = v;
        }
        if (first !== first) { pen = false; continue; }
        const x = toX((a + b - 1) / 2);
        if (pen && !broken) ctx.lineTo(x, toY(first)); else ctx.moveTo(x, toY(first));
        ctx.lineTo(x, toY(lo));
        ctx.lineTo(x, toY(hi));
        ctx.lineTo(x, toY(last));
        pen = true;
      }
    }
    ctx.stroke();
  }

  function drawGaps(ctx, toX, top, height, x0, x1) {
    for (const [first, count, filled] of selected.gaps) {
      if (first + count - 1 < x0 - 1 || first > x1 + 1) continue;
      const a = toX(first - 0.5), b = toX(first + count - 0.5);
      ctx.fillStyle = filled ? "rgba(255,160,0,0.22)" : "rgba(120,120,120,0.25)";
      ctx.fillRect(a, top, Math.max(1, b - a), height);
    }
  }

  function drawPlot(def) {
    const canvas = document.getElementById(def.id);
    const { ctx, w, h } = sizeCanvas(canvas);
    ctx.clearRect(0, 0, w, h);
    if (!series) return;
    const lines = def.lines();
    const [x0, x1] = range;
    const pw = w - margin.left - margin.right, ph = h - margin.top - margin.bottom;
    const i0 = Math.max(0, Math.floor(x0)), i1 = Math.min(frames - 1, Math.ceil(x1));
    const [y0, y1] = extent(lines, i0, i1);
    const toX = (f) => margin.left + (f - x0) / Math.max(1e-9, x1 - x0) * pw;
    const toY = (v) => margin.top + (1 - (v - y0) / (y1 - y0)) * ph;
    ctx.save();
    ctx.beginPath(); ctx.rect(margin.left, margin.top, pw, ph); ctx.clip();
    drawGaps(ctx, toX, margin.top, ph, x0, x1);
    ctx.strokeStyle = "#e6e8eb"; ctx.lineWidth = 1;
    for (const t of niceTicks(y0, y1, 4)) { ctx.beginPath(); ctx.moveTo(margin.left, toY(t)); ctx.lineTo(w - margin.right, toY(t)); ctx.stroke(); }
    lines.forEach(([name, y]) => {
      ctx.strokeStyle = name === "raw" ? getCss("--raw") : getCss("--smooth");
      ctx.lineWidth = name === "raw" ? 1 : 1.5;
      drawLine(ctx, y, x0, x1, toX, toY, Math.max(1, Math.floor(pw)));
    });
    if (frame >= x0 && frame <= x1) {
      ctx.strokeStyle = "rgba(214,39,40,0.6)"; ctx.lineWidth = 1;
      ctx.beginPath(); ctx.moveTo(toX(frame), margin.top); ctx.lineTo(toX(frame), margin.top + ph); ctx.stroke();
    }
    ctx.restore();
    ctx.fillStyle = "#4a4f57"; ctx.font = "11px system-ui, sans-serif";
    ctx.textAlign = "right"; ctx.textBaseline = "middle";
    for (const t of niceTicks(y0, y1, 4)) ctx.fillText(label(t), margin.left - 6, toY(t));
    ctx.textAlign = "center"; ctx.textBaseline = "top";
    for (const t of niceTicks(x0 / rate, x1 / rate, 8)) {
      const x = toX(t * rate);
      if (x >= margin.left && x <= w - margin.right) ctx.fillText(label(t) + " s", x, margin.top + ph + 4);
    }
    ctx.textAlign = "left"; ctx.textBaseline = "top"; ctx.font = "12px system-ui, sans-serif";
    ctx.fillText(def.title + " (" + def.unit(unitOf(selected)) + ")" + (def.note ? def.note() : ""), margin.left, 2);
    ctx.strokeStyle = "#c9ccd1"; ctx.strokeRect(margin.left, margin.top, pw, ph);
  }
  plotDefs[2].note = () => series.fitVelocity ? ": raw by central differences, smoothed the fit's derivative" : ": central differences";
  plotDefs[3].note = () => series.fitAcceleration ? ": raw by central differences, smoothed the fit's derivative" : ": central differences";

  const overview = document.getElementById("overview");
  function drawOverview() {
    const { ctx, w, h } = sizeCanvas(overview);
    ctx.clearRect(0, 0, w, h);
    if (!series) return;
    const pw = w - margin.left - margin.right;
    const toX = (f) => margin.left + f / Math.max(1, frames - 1) * pw;
    const [y0, y1] = extent([["raw", series.raw], ["smoothed", series.smooth]], 0, frames - 1);
    const toY = (v) => 4 + (1 - (v - y0) / (y1 - y0)) * (h - 8);
    drawGaps(ctx, toX, 0, h, 0, frames - 1);
    ctx.strokeStyle = getCss("--raw"); ctx.lineWidth = 1;
    drawLine(ctx, series.raw, 0, frames - 1, toX, toY, Math.floor(pw));
    ctx.strokeStyle = getCss("--smooth");
    drawLine(ctx, series.smooth, 0, frames - 1, toX, toY, Math.floor(pw));
    ctx.fillStyle = "rgba(31,111,209,0.12)";
    ctx.strokeStyle = getCss("--smooth");
    const a = toX(range[0]), b = toX(range[1]);
    ctx.fillRect(a, 0, Math.max(2, b - a), h);
    ctx.strokeRect(a, 0.5, Math.max(2, b - a), h - 1);
    if (brush && brush.canvas === overview) {
      ctx.fillStyle = "rgba(214,39,40,0.15)";
      ctx.fillRect(Math.min(brush.x0, brush.x1), 0, Math.abs(brush.x1 - brush.x0), h);
    }
  }

  function drawPlots() {
    drawOverview();
    for (const def of plotDefs) drawPlot(def);
    if (brush && brush.canvas !== overview) {
      const { ctx, h } = sizeCanvas(brush.canvas);
      ctx.fillStyle = "rgba(214,39,40,0.15)";
      ctx.fillRect(Math.min(brush.x0, brush.x1), 0, Math.abs(brush.x1 - brush.x0), h);
    }
    const a = Math.round(range[0]), b = Math.round(range[1]);
    rangeLabel.textContent = "frames " + (a + 1) + "-" + (b + 1) + " of " + frames + " (" +
      (a / rate).toFixed(2) + "-" + (b / rate).toFixed(2) + " s)";
    rangeLabel.dataset.first = String(a);
    rangeLabel.dataset.last = String(b);
  }

  function setRange(a, b) {
    const last = Math.max(1, frames - 1);
    a = Math.max(0, Math.min(last, a));
    b = Math.max(0, Math.min(last, b));
    if (b - a < 4) { const mid = (a + b) / 2; a = Math.max(0, mid - 2); b = Math.min(last, mid + 2); }
    range = [a, b];
    drawPlots();
  }
  document.getElementById("reset-zoom").addEventListener("click", () => setRange(0, frames - 1));

  // Drag across a plot or the strip: zoom to what was brushed. A click: move the playback there.
  let brush = null;
  function frameAt(canvas, x) {
    const pw = canvas.clientWidth - margin.left - margin.right;
    const t = (x - margin.left) / pw;
    return canvas === overview ? t * (frames - 1) : range[0] + t * (range[1] - range[0]);
  }
  for (const canvas of [overview, ...plotDefs.map((d) => document.getElementById(d.id))]) {
    canvas.addEventListener("pointerdown", (e) => {
      const x = e.clientX - canvas.getBoundingClientRect().left;
      brush = { canvas, x0: x, x1: x };
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener("pointermove", (e) => {
      if (!brush || brush.canvas !== canvas) return;
      brush.x1 = e.clientX - canvas.getBoundingClientRect().left;
      drawPlots();
    });
    canvas.addEventListener("pointerup", () => {
      if (!brush || brush.canvas !== canvas) return;
      const b = brush;
      brush = null;
      const f0 = frameAt(canvas, Math.min(b.x0, b.x1)), f1 = frameAt(canvas, Math.max(b.x0, b.x1));
      if (Math.abs(b.x1 - b.x0) >= 4) setRange(f0, f1); else setFrame(f0);
    });
    canvas.addEventListener("dblclick", () => setRange(0, frames - 1));
  }

  const channelSelect = document.getElementById("channel-select");
  function selectChannel(name) {
    const ch = byName.get(name);
    if (!ch) return false;
    selected = ch;
    const raw = column("raw", ch.column), smooth = column("smooth", ch.column);
    const residual = new Float32Array(raw.length);
    for (let i = 0; i < raw.length; i++) residual[i] = smooth[i] - raw[i];
    // The fit's derivatives where it has them (a rotation group's channels have none: NaN).
    const finite = (y) => y && y.some((v) => v === v);
    const vel = meta.fitDerivatives && finite(column("vel", ch.column)) ? column("vel", ch.column) : null;
    const acc = meta.fitDerivatives && finite(column("acc", ch.column)) ? column("acc", ch.column) : null;
    const velRaw = differentiate(raw);
    const velSmooth = vel || differentiate(smooth);
    series = { raw, smooth, residual, velRaw, velSmooth, accRaw: differentiate(velRaw),
      accSmooth: acc || differentiate(differentiate(smooth)), fitVelocity: !!vel, fitAcceleration: !!acc };
    channelSelect.value = name;
    const r = results[ch.result];
    const m = r.metrics;
    const chosen = ch.chosen.filter(([, v]) => v !== "-").map(([k, v]) => k + " " + v).join(", ");
    document.getElementById("channel-info").textContent =
      (r.filter ? r.filter + ": " : "") + "%SM1 " + fixed2(num(m.pct_sm1)) + ", %SM2 " + fixed2(num(m.pct_sm2)) +
      ", RMS deviation " + general4(num(m.rms_deviation)) + " " + unitOf(ch) +
      (m.needs_review ? ", needs review" : "") + (chosen ? "; " + chosen : "") +
      (ch.gapsText ? "; gaps " + ch.gapsText : "");
    document.querySelectorAll("#summary-table tbody tr").forEach((tr) => {
      tr.classList.toggle("selected", tr.dataset.channel === name);
    });
    drawPlots();
    return true;
  }
  channelSelect.addEventListener("change", () => selectChannel(channelSelect.value));

  // ---- The summary table. ----
  const keys = [
    { key: "name", head: "channel", text: true, value: (r) => r.name, show: (r) => r.name },
    { key: "filter", head: "filter", text: true, value: (r) => r.filter || "", show: (r) => r.filter || "-" },
  ];
  (channels.length ? channels[0].chosen : []).forEach(([head], k) => {
    keys.push({ key: "chosen" + k, head, text: true, value: (r, ch) => ch ? ch.chosen[k][1] : "", show: (r, ch) => ch ? ch.chosen[k][1] : "-" });
  });
  const metric = (field, head, format) => ({ key: field, head, value: (r) => num(r.metrics[field]), show: (r) => format(num(r.metrics[field])) });
  keys.push(metric("sm1_before", "SM10", fixed2), metric("sm1_after", "SM11", fixed2), metric("pct_sm1", "%SM1", fixed2),
    metric("sm2_before", "SM20", fixed2), metric("sm2_after", "SM21", fixed2), metric("pct_sm2", "%SM2", fixed2),
    metric("rms_deviation", "RMS dev", general4),
    { key: "max_abs_deviation", head: "max dev", value: (r) => maxDeviation(r.metrics), show: (r) => "max_abs_deviation" in r.metrics ? general4(maxDeviation(r.metrics)) : "-" },
    { key: "gaps", head: "gaps", text: true, value: (r, ch) => (r.gaps || []).length, show: (r, ch) => ch && ch.gapsText ? ch.gapsText : "-" },
    { key: "needs_review", head: "review", text: true, value: (r) => r.metrics.needs_review ? 1 : 0, show: (r) => r.metrics.needs_review ? "REVIEW" : "" });
  const table = document.getElementById("summary-table");
  const headRow = document.createElement("tr");
  keys.forEach((k) => {
    const th = document.createElement("th");
    th.textContent = k.head;
    th.dataset.sort = k.key;
    if (k.text) th.classList.add("text");
    th.addEventListener("click", () => sortBy(k.key, sortKey === k.key ? -sortDirection : (k.text && k.key !== "needs_review" ? 1 : -1)));
    headRow.appendChild(th);
  });
  table.tHead.appendChild(headRow);
  const rows = results.map((r, i) => {
    const ch = byName.get(r.name);
    const tr = document.createElement("tr");
    tr.dataset.channel = r.name;
    tr.dataset.index = String(i);
    if (r.metrics.needs_review) tr.classList.add("review");
    if (!ch) tr.classList.add("no-plot");
    keys.forEach((k) => {
      const td = document.createElement("td");
      td.textContent = k.show(r, ch);
      td.dataset.key = k.key;
      const v = k.value(r, ch);
      td.dataset.value = String(v);
      if (k.text) td.classList.add("text");
      if (k.key === "needs_review") td.classList.add("flag");
      tr.appendChild(td);
    });
    if (ch) tr.addEventListener("click", () => selectChannel(r.name));
    return { tr, r, ch };
  });
  let sortKey = null, sortDirection = -1;
  // Review first, then the key (descending for numbers by default); ties keep the file's order.
  function sortBy(key, direction) {
    sortKey = key;
    sortDirection = direction;
    const k = keys.find((x) => x.key === key);
    const sorted = rows.slice().sort((a, b) => {
      const review = (b.r.metrics.needs_review ? 1 : 0) - (a.r.metrics.needs_review ? 1 : 0);
      if (key !== "needs_review" && review !== 0) return review;
      const va = k.value(a.r, a.ch), vb = k.value(b.r, b.ch);
      let c = typeof va === "number" && typeof vb === "number"
        ? (va === vb ? 0 : Number.isNaN(va) ? 1 : Number.isNaN(vb) ? -1 : va < vb ? -1 : 1)
        : String(va).localeCompare(String(vb), undefined, { numeric: true });
      if (c === 0) return Number(a.tr.dataset.index) - Number(b.tr.dataset.index);
      return c * direction;
    });
    const body = table.tBodies[0];
    sorted.forEach((row) => body.appendChild(row.tr));
    headRow.querySelectorAll("th").forEach((th) => {
      th.classList.toggle("sorted-asc", th.dataset.sort === key && direction > 0);
      th.classList.toggle("sorted-desc", th.dataset.sort === key && direction < 0);
    });
  }
  sortBy("pct_sm1", -1);
  const reviewCount = summary.channels_needing_review ? Number(summary.channels_needing_review) : 0;
  const rotationReviews = rotations.filter((g) => g.metrics && g.metrics.needs_review).length;
  document.getElementById("summary-note").textContent =
    results.length + " channels; " + reviewCount + " need review (%SM1 above the review threshold)" +
    (rotations.length ? "; " + rotations.length + " rotation groups, " + rotationReviews + " need review" : "") +
    ". Click a row to plot it; click a heading to sort (channels needing review stay first).";

  if (rotations.length) {
    const box = document.getElementById("rotations");
    const title = document.createElement("h3");
    title.textContent = "Rotation groups, smoothed as rotations (geodesic angles, in each group's unit)";
    box.appendChild(title);
    const t = document.createElement("table");
    t.id = "rotations-table";
    const head = document.createElement("tr");
    ["rotation", "channels", "SM10", "SM11", "%SM1", "SM20", "SM21", "%SM2", "RMS dev", "max dev", "review"].forEach((x, i) => {
      const th = document.createElement("th"); th.textContent = x; if (i < 2) th.classList.add("text"); head.appendChild(th);
    });
    t.createTHead().appendChild(head);
    const body = t.createTBody();
    rotations.slice().sort((a, b) => (b.metrics.needs_review ? 1 : 0) - (a.metrics.needs_review ? 1 : 0)).forEach((g) => {
      const tr = document.createElement("tr");
      tr.dataset.rotation = g.name;
      if (g.metrics.needs_review) tr.classList.add("review");
      const m = g.metrics;
      [[g.name, "name"], [g.channels.join(","), "channels"], [fixed2(num(m.sm1_before)), "sm1_before"], [fixed2(num(m.sm1_after)), "sm1_after"],
        [fixed2(num(m.pct_sm1)), "pct_sm1"], [fixed2(num(m.sm2_before)), "sm2_before"], [fixed2(num(m.sm2_after)), "sm2_after"],
        [fixed2(num(m.pct_sm2)), "pct_sm2"], [general4(num(m.rms_deviation)), "rms_deviation"],
        ["max_abs_deviation" in m ? general4(maxDeviation(m)) : "-", "max_abs_deviation"], [m.needs_review ? "REVIEW" : "", "needs_review"]].forEach(([text, key], i) => {
        const td = document.createElement("td"); td.textContent = text; td.dataset.key = key;
        if (i < 2) td.classList.add("text");
        if (key === "needs_review") td.classList.add("flag");
        tr.appendChild(td);
      });
      body.appendChild(tr);
    });
    box.appendChild(t);
  }

  // ---- Start: the first channel of the table (review first, highest %SM1) is plotted. ----
  const ordered = Array.from(table.tBodies[0].rows).map((tr) => tr.dataset.channel).filter((n) => byName.has(n));
  channels.slice().sort((a, b) => ordered.indexOf(a.name) - ordered.indexOf(b.name)).forEach((ch) => {
    const option = document.createElement("option");
    option.value = ch.name;
    option.textContent = ch.name + (results[ch.result].metrics.needs_review ? "  (review)" : "");
    channelSelect.appendChild(option);
  });
  if (channels.length === 0) {
    document.getElementById("channel-info").textContent = "No channel to plot.";
  }
  window.addEventListener("resize", () => { drawStage(); drawPlots(); });
  if (ordered.length) selectChannel(ordered[0]);
  setFrame(0);

  // For scripts and tests: the state the page shows.
  window.smoothdReport = {
    meta,
    frame: () => frame,
    setFrame,
    playing: () => playing,
    range: () => range.slice(),
    setRange,
    selected: () => (selected ? selected.name : null),
    series: () => series,
    format: { fixed2, general4 },
    screenPoints: () => drawnPoints.map((p) => p.slice()),
    pickNode,
    selectChannel,
    positions: (f, kind) => positions(f, kind || "raw"),
    nodes: nodes.map((n) => n.name),
    reviewNodes: nodes.filter((n, i) => nodeReview[i]).map((n) => n.name),
    loadedMs: performance.now(),
  };
})();
