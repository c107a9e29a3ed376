// The figure's forward kinematics: client/formats/figure.h states the rule.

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
  return [
    m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
    m[6] * v[0] + m[7] * v[1] + m[8] * v[2]
  ];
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
    origin.push([
      parentP[0] + moved[0] + offset[0], parentP[1] + moved[1] + offset[1],
      parentP[2] + moved[2] + offset[2]
    ]);
  }
  return origin;
}
const nodeReview = nodes.map((n) => n.rot.concat(n.trans).some(([c]) => reviewColumns.has(c)));
