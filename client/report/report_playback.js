// The motion played back on the stage canvas: a fixed or following orthographic camera,
// turned by dragging; original and smoothed overlaid or side by side.

// ---- Playback. ----
const stage = document.getElementById('stage');
const slider = document.getElementById('frame');
const playButton = document.getElementById('play');
const speed = document.getElementById('speed');
const layout = document.getElementById('layout');
const follow = document.getElementById('follow');
let frame = 0, playing = false, framePosition = 0, lastTime = null;
let yaw = 0.6, pitch = 0.25;
slider.max = String(Math.max(0, frames - 1));
follow.checked = figure.kind === 'skeleton';

// A vertical-up frame: y up stays; z up turns -90 degrees about x.
function upright(p) {
  return figure.up === 2 ? [p[0], p[2], -p[1]] : p;
}
function view(p) {
  return project(upright(p));
}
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
        if (Number.isFinite(q[k])) {
          lo[k] = Math.min(lo[k], q[k]);
          hi[k] = Math.max(hi[k], q[k]);
        }
      }
    }
  }
  return {lo, hi};
}
let motionBounds = null, figureSize = 0;  // The whole motion's box; the figure's largest.
if (figure.kind !== 'none' && frames > 0) {
  const step = Math.max(1, Math.floor(frames / 400));
  for (let f = 0; f < frames; f += step) {
    const b = bounds([f], 'raw');
    figureSize =
        Math.max(figureSize, ...[0, 1, 2].map((k) => b.hi[k] - b.lo[k]).filter(Number.isFinite));
    motionBounds = motionBounds ? {
      lo: motionBounds.lo.map((v, k) => Math.min(v, b.lo[k])),
      hi: motionBounds.hi.map((v, k) => Math.max(v, b.hi[k]))
    } :
                                  b;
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
  const ctx = canvas.getContext('2d');
  ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
  return {ctx, w, h};
}

let drawnPoints = [], drawnIndex = [];  // The last drawing's points (CSS pixels), their nodes.
function drawFigure(ctx, points, box, color, width, highlight, dot) {
  const [ox, oy, scale] = box;
  const screen = points.map((p) => {
    const v = view(p);
    return [ox + v[0] * scale, oy - v[1] * scale];
  });
  screen.forEach((s, i) => {
    if (Number.isFinite(s[0]) && Number.isFinite(s[1])) {
      drawnPoints.push(s);
      drawnIndex.push(i);
    }
  });
  ctx.lineCap = 'round';
  for (let i = 0; i < nodes.length; i++) {
    const n = nodes[i], s = screen[i];
    if (!Number.isFinite(s[0]) || !Number.isFinite(s[1])) continue;
    const red = highlight && nodeReview[i];
    if (n.parent >= 0) {
      const p = screen[n.parent];
      if (Number.isFinite(p[0]) && Number.isFinite(p[1])) {
        ctx.strokeStyle = red ? getCss('--review') : color;
        ctx.lineWidth = width;
        ctx.beginPath();
        ctx.moveTo(p[0], p[1]);
        ctx.lineTo(s[0], s[1]);
        ctx.stroke();
      }
    }
    const radius = figure.kind === 'markers' ? (red ? dot + 1.5 : dot) : (red ? 4 : 0);
    if (radius > 0) {
      ctx.fillStyle = red ? getCss('--review') : color;
      ctx.beginPath();
      ctx.arc(s[0], s[1], radius, 0, 2 * Math.PI);
      ctx.fill();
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
  if (figure.kind === 'none') return;
  const {ctx, w, h} = sizeCanvas(stage);
  ctx.clearRect(0, 0, w, h);
  drawnPoints = [];
  drawnIndex = [];
  const raw = positions(frame, 'raw'), smooth = positions(frame, 'smooth');
  // Fixed: the whole motion in view. Follow: the figure at its largest, centred on it now.
  let b = motionBounds;
  if (follow.checked) {
    const now = bounds([frame], 'raw');
    if ([0, 1, 2].every((k) => Number.isFinite(now.lo[k]))) b = now;
  }
  const side = layout.value === 'side';
  const panels = side ? 2 : 1;
  const pw = w / panels;
  const extent = follow.checked ?
      figureSize :
      Math.max(1e-9, ...[0, 1, 2].map((k) => b.hi[k] - b.lo[k]).filter(Number.isFinite));
  const scale = 0.85 * Math.min(pw, h) / extent;
  const center = project([0, 1, 2].map((k) => (b.lo[k] + b.hi[k]) / 2));
  for (let panel = 0; panel < panels; panel++) {
    const box = [pw * panel + pw / 2 - center[0] * scale, h / 2 + center[1] * scale, scale];
    if (!side || panel === 0)
      drawFigure(
          ctx, raw, box, side ? '#5d636b' : 'rgba(138,143,152,0.75)', side ? 2.5 : 5, side,
          side ? 3 : 5);
    if (!side || panel === 1) drawFigure(ctx, smooth, box, getCss('--smooth'), 2, true, 3);
    if (side) {
      ctx.fillStyle = '#4a4f57';
      ctx.font = '12px system-ui, sans-serif';
      ctx.fillText(panel === 0 ? 'original' : 'smoothed', pw * panel + 10, 18);
    }
  }
}

const frameLabel = document.getElementById('frame-label');
function setFrame(f) {
  frame = Math.max(0, Math.min(frames - 1, Math.round(f)));
  framePosition = frame;
  slider.value = String(frame);
  frameLabel.textContent =
      'frame ' + (frame + 1) + ' / ' + frames + '  ' + (frame / rate).toFixed(3) + ' s';
  drawStage();
  drawPlots();
}
function tick(time) {
  if (!playing) {
    lastTime = null;
    return;
  }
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
  playButton.textContent = playing ? 'Pause' : 'Play';
  if (playing) requestAnimationFrame(tick);
}
playButton.addEventListener('click', () => setPlaying(!playing));
slider.addEventListener('input', () => setFrame(Number(slider.value)));
layout.addEventListener('change', drawStage);
follow.addEventListener('change', drawStage);
// Drag: turn the view. Click a joint or marker: plot its channel (one needing review first).
let turning = null;
stage.addEventListener('pointerdown', (e) => {
  turning = [e.clientX, e.clientY, yaw, pitch];
  stage.setPointerCapture(e.pointerId);
});
stage.addEventListener('pointermove', (e) => {
  if (!turning) return;
  yaw = turning[2] + (e.clientX - turning[0]) * 0.01;
  pitch = Math.max(-1.5, Math.min(1.5, turning[3] + (e.clientY - turning[1]) * 0.01));
  drawStage();
});
stage.addEventListener('pointerup', (e) => {
  const moved = turning ? Math.hypot(e.clientX - turning[0], e.clientY - turning[1]) : 99;
  turning = null;
  if (moved < 4)
    pickNode(
        e.clientX - stage.getBoundingClientRect().left,
        e.clientY - stage.getBoundingClientRect().top);
});
function pickNode(x, y) {
  let best = -1, distance = 12;
  drawnPoints.forEach((p, i) => {
    const d = Math.hypot(p[0] - x, p[1] - y);
    if (d < distance) {
      distance = d;
      best = drawnIndex[i];
    }
  });
  if (best < 0) return null;
  const own = nodes[best]
                  .rot.concat(nodes[best].trans)
                  .map(([c]) => meta.columns[c])
                  .filter((n) => byName.has(n));
  const name = own.find((n) => reviewColumns.has(meta.columns.indexOf(n))) || own[0];
  document.getElementById('picked').textContent =
      nodes[best].name + (name ? ': ' + name : ': no channel in this report');
  if (name) selectChannel(name);
  return nodes[best].name;
}
document.addEventListener('keydown', (e) => {
  const target = e.target.tagName;
  if (target === 'SELECT' || (target === 'INPUT' && e.target !== slider) || e.ctrlKey ||
      e.metaKey || e.altKey)
    return;
  if (e.key === ' ') {
    setPlaying(!playing);
    e.preventDefault();
  } else if (e.target !== slider && (e.key === 'ArrowRight' || e.key === 'ArrowLeft')) {
    setFrame(frame + (e.key === 'ArrowRight' ? 1 : -1) * (e.shiftKey ? 10 : 1));
    e.preventDefault();
  }
});

if (figure.kind === 'none') {
  document.querySelectorAll('#playback-section > :not(h2)').forEach((e) => {
    e.hidden = true;
  });
  const note = document.getElementById('no-figure');
  note.hidden = false;
  note.textContent =
      'This file has no skeleton (BVH, ASF/AMC) or markers (position channels NAME.X, ' +
      'NAME.Y, NAME.Z) to play back.';
} else {
  document.getElementById('review-legend').textContent =
      (figure.kind === 'markers' ? 'marker' : 'joint') + ' whose channels need review';
}
