// The offline viewer page's script (host/report/viewer.cpp writes the page around it and embeds
// this file at build time): a canvas 2-D perspective view of the tracks in the page's JSON data.
'use strict';
const D = JSON.parse(document.getElementById('data').textContent);
const J = D.parents.length, T = D.tracks[0].p.length / (3 * J);
const cv = document.getElementById('view'), g = cv.getContext('2d');
const slider = document.getElementById('frame'), label = document.getElementById('label');
const play = document.getElementById('play'), layout = document.getElementById('layout'), follow = document.getElementById('follow');
slider.max = T - 1;
const S = {frame: 0, playing: true, yaw: 0.6, pitch: 0.35, zoom: 1, side: D.side, follow: true, axes: false, last: 0, acc: 0};
const axes = document.getElementById('axes');
if (!D.tracks.some(tr => tr.q)) axes.style.display = 'none';
const BG = [248, 248, 248];

function at(k, t, j) { const p = D.tracks[k].p, i = 3 * (t * J + j); return [p[i], p[i + 1], p[i + 2]]; }

// Floor and height from every joint of every track; the whole path's centre and reach.
let mx = 0, mz = 0, n = 0, floor = Infinity, roof = -Infinity;
for (const tr of D.tracks) for (let i = 0; i < tr.p.length; i += 3) {
  mx += tr.p[i]; mz += tr.p[i + 2]; n++; floor = Math.min(floor, tr.p[i + 1]); roof = Math.max(roof, tr.p[i + 1]);
}
mx /= n; mz /= n;
let reach = 0;
for (const tr of D.tracks) for (let i = 0; i < tr.p.length; i += 3) reach = Math.max(reach, Math.hypot(tr.p[i] - mx, tr.p[i + 2] - mz));
const cy = (floor + roof) / 2, height = roof - floor;
// The followed point: each frame's mean pelvis over the tracks, smoothed over a second, so the
// camera glides with a walk instead of bobbing with each step.
const raw = [], path = [];
for (let t = 0; t < T; t++) {
  let x = 0, z = 0;
  D.tracks.forEach((tr, k) => { const p = at(k, t, 0); x += p[0]; z += p[2]; });
  raw.push([x / D.tracks.length, z / D.tracks.length]);
}
for (let t = 0; t < T; t++) {
  let x = 0, z = 0, c = 0;
  for (let u = Math.max(0, t - 15); u <= Math.min(T - 1, t + 15); u++) { x += raw[u][0]; z += raw[u][1]; c++; }
  path.push([x / c, z / c]);
}
// How far the followed point strays from the smoothed path, so the subject stays in view.
let sway = 0;
for (let t = 0; t < T; t++) D.tracks.forEach((tr, k) => {
  for (let j = 0; j < J; j++) { const p = at(k, t, j); sway = Math.max(sway, Math.hypot(p[0] - path[t][0], p[2] - path[t][1])); }
});
function centre() { return S.follow ? path[S.frame] : [mx, mz]; }
function spread() { return S.side ? 0.6 * (D.tracks.length - 1) : 0; }
function dist() {
  const near = Math.max(2.5, 1.7 * height + 1.2, 2.4 * sway + 1.2);
  return S.zoom * (S.follow ? near : Math.max(near, 2.2 * reach + 1.5)) + 1.6 * spread();
}

function offset(k) { return S.side && k >= 0 ? (k - (D.tracks.length - 1) / 2) * 1.2 : 0; }

function project(p, k) {
  const c0 = centre(), x = p[0] - c0[0] + offset(k), y = p[1] - cy, z = p[2] - c0[1];
  const c = Math.cos(S.yaw), s = Math.sin(S.yaw);
  const x1 = c * x + s * z, z1 = -s * x + c * z;
  const cp = Math.cos(S.pitch), sp = Math.sin(S.pitch);
  const y2 = cp * y - sp * z1, z2 = sp * y + cp * z1 + dist();
  const f = 1.2 * Math.min(cv.width, cv.height);
  return [cv.width / 2 + f * x1 / z2, cv.height / 2 - f * y2 / z2, z2];
}

function line(a, b, color, w) {
  if (a[2] <= 0.05 || b[2] <= 0.05) return;
  g.strokeStyle = color; g.lineWidth = w;
  g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke();
}

// Half-metre floor lines around the view's centre, fixed to the world so they slide past a walker.
function grid() {
  const c = centre(), x0 = Math.round(c[0] / 0.5) * 0.5, z0 = Math.round(c[1] / 0.5) * 0.5, r = 4 + spread();
  for (let v = -r; v <= r + 1e-6; v += 0.5) {
    line(project([x0 + v, floor, z0 - r], -1), project([x0 + v, floor, z0 + r], -1), '#d8d8d8', 1);
    line(project([x0 - r, floor, z0 + v], -1), project([x0 + r, floor, z0 + v], -1), '#d8d8d8', 1);
  }
}

// A scene's surface: brown dots, nearer ones larger.
function draw_surface() {
  g.fillStyle = '#a0785a';
  for (let i = 0; i < D.surface.length; i += 3) {
    const s = project([D.surface[i], D.surface[i + 1], D.surface[i + 2]], -1);
    if (s[2] > 0.05) g.fillRect(s[0] - 1, s[1] - 1, 2, 2);
  }
}

// A foot is in contact when it is within 5 cm of the floor and moves slower than 0.3 m/s.
function contact(k, t, j) {
  const p = at(k, t, j), q = at(k, Math.min(T - 1, t + 1), j);
  const v = Math.hypot(q[0] - p[0], q[1] - p[1], q[2] - p[2]) * D.fps;
  return p[1] - floor < 0.05 && v < 0.3;
}

function mark_at(t) { return D.marks.find(m => t >= m[0] && t < m[1]); }

// The camera of a monocular fit: its centre and a frustum 0.4 m deep, in the world.
function camera_ray(u, v) {
  const C = D.camera, R = C.R, x = (u - C.cx) / C.fx, y = (v - C.cy) / C.fy;
  return [R[0] * x + R[3] * y + R[6], R[1] * x + R[4] * y + R[7], R[2] * x + R[5] * y + R[8]];
}
function draw_camera() {
  const C = D.camera, R = C.R, t = C.t;
  const o = [-(R[0] * t[0] + R[3] * t[1] + R[6] * t[2]), -(R[1] * t[0] + R[4] * t[1] + R[7] * t[2]), -(R[2] * t[0] + R[5] * t[1] + R[8] * t[2])];
  const corners = [[0, 0], [C.w, 0], [C.w, C.h], [0, C.h]].map(([u, v]) => {
    const d = camera_ray(u, v), s = 0.4 / Math.hypot(d[0], d[1], d[2]);
    return [o[0] + s * d[0], o[1] + s * d[1], o[2] + s * d[2]];
  });
  const po = project(o, -1), pc = corners.map(c => project(c, -1));
  for (let i = 0; i < 4; i++) { line(po, pc[i], '#555', 1.5); line(pc[i], pc[(i + 1) % 4], '#555', 1.5); }
}

// The inset: the camera's image, its keypoints (grey, confidence > 0) and each track projected.
const inset = document.getElementById('cam'), gi = inset ? inset.getContext('2d') : null;
function image_of(X) {
  const C = D.camera, R = C.R;
  const x = R[0] * X[0] + R[1] * X[1] + R[2] * X[2] + C.t[0], y = R[3] * X[0] + R[4] * X[1] + R[5] * X[2] + C.t[1];
  const z = R[6] * X[0] + R[7] * X[1] + R[8] * X[2] + C.t[2];
  return z > 1e-6 ? [C.fx * x / z + C.cx, C.fy * y / z + C.cy] : null;
}
function draw_inset(t) {
  const C = D.camera, s = inset.width / C.w;
  gi.fillStyle = '#fff'; gi.fillRect(0, 0, inset.width, inset.height);
  gi.strokeStyle = '#999'; gi.lineWidth = 1; gi.strokeRect(0.5, 0.5, inset.width - 1, inset.height - 1);
  D.tracks.forEach((tr, k) => {
    gi.strokeStyle = tr.color; gi.lineWidth = 1.5;
    for (let j = 1; j < J; j++) {
      const a = image_of(at(k, t, D.parents[j])), b = image_of(at(k, t, j));
      if (!a || !b) continue;
      gi.beginPath(); gi.moveTo(s * a[0], s * a[1]); gi.lineTo(s * b[0], s * b[1]); gi.stroke();
    }
  });
  gi.fillStyle = '#333';
  for (let j = 0; j < J; j++) {
    const i = 3 * (t * J + j);
    if (C.kp[i + 2] > 0) { gi.beginPath(); gi.arc(s * C.kp[i], s * C.kp[i + 1], 2.5, 0, 2 * Math.PI); gi.fill(); }
  }
}

function draw() {
  const t = S.frame;
  g.fillStyle = 'rgb(' + BG.join(',') + ')';
  g.fillRect(0, 0, cv.width, cv.height);
  grid();
  draw_surface();
  if (D.camera) draw_camera();
  D.tracks.forEach((tr, k) => {
    for (let j = 1; j < J; j++) line(project(at(k, t, D.parents[j]), k), project(at(k, t, j), k), tr.color, 3);
    g.fillStyle = tr.color;
    for (let j = 0; j < J; j++) {
      const s = project(at(k, t, j), k);
      if (s[2] > 0.05) { g.beginPath(); g.arc(s[0], s[1], 2.5, 0, 2 * Math.PI); g.fill(); }
    }
    // Bone axes from the global rotations: x red, y green, z blue, 7 cm; twist shows as their turn.
    if (S.axes && tr.q) for (let j = 0; j < J; j++) {
      const i = 4 * (t * J + j), w = tr.q[i], x = tr.q[i + 1], y = tr.q[i + 2], z = tr.q[i + 3], p = at(k, t, j), s = project(p, k);
      const cols = [[1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)],
                    [2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)],
                    [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)]];
      ['#d62728', '#2ca02c', '#1f77b4'].forEach((c, a) =>
        line(s, project([p[0] + 0.07 * cols[a][0], p[1] + 0.07 * cols[a][1], p[2] + 0.07 * cols[a][2]], k), c, 1.5));
    }
    for (const j of D.feet) if (contact(k, t, j)) {
      const p = at(k, t, j), s = project([p[0], floor, p[2]], k);
      g.fillStyle = '#f28e2b'; g.beginPath(); g.arc(s[0], s[1], 5, 0, 2 * Math.PI); g.fill();
    }
  });
  const m = mark_at(t);
  if (m) {
    g.strokeStyle = '#e15759'; g.lineWidth = 4; g.strokeRect(2, 2, cv.width - 4, cv.height - 4);
    g.fillStyle = '#e15759'; g.font = 'bold 16px sans-serif';
    g.fillText(D.mark_label + ': frames ' + m[0] + '..' + (m[1] - 1), 12, 26);
  }
  if (gi) draw_inset(t);
  slider.value = t;
  label.textContent = 'frame ' + t + ' / ' + (T - 1) + '  (' + (t / D.fps).toFixed(2) + ' s)' + (m ? '  ' + D.mark_label : '');
}

// The timeline: each marked range as a red band under the slider.
const bands = document.getElementById('marks');
for (const m of D.marks) {
  const b = document.createElement('span');
  b.className = 'band';
  b.style.left = (100 * m[0] / Math.max(1, T - 1)) + '%';
  b.style.width = (100 * (m[1] - m[0]) / Math.max(1, T - 1)) + '%';
  b.title = D.mark_label + ': frames ' + m[0] + '..' + (m[1] - 1);
  bands.appendChild(b);
}

function tick(now) {
  if (S.playing) {
    S.acc += Math.min(100, now - (S.last || now));
    while (S.acc >= 1000 / D.fps) { S.acc -= 1000 / D.fps; S.frame = (S.frame + 1) % T; }
    draw();
  }
  S.last = now;
  requestAnimationFrame(tick);
}

function set_layout_text() { layout.textContent = S.side ? 'overlay' : 'side by side'; }
set_layout_text();
play.onclick = () => { S.playing = !S.playing; play.textContent = S.playing ? 'pause' : 'play'; };
layout.onclick = () => { S.side = !S.side; set_layout_text(); draw(); };
axes.onclick = () => { S.axes = !S.axes; axes.textContent = S.axes ? 'no axes' : 'bone axes'; draw(); };
follow.onclick = () => { S.follow = !S.follow; follow.textContent = S.follow ? 'whole path' : 'follow'; draw(); };
slider.addEventListener('input', () => { S.frame = +slider.value; draw(); });
let drag = null;
cv.onmousedown = e => { drag = [e.clientX, e.clientY]; };
window.onmouseup = () => { drag = null; };
window.onmousemove = e => {
  if (!drag) return;
  S.yaw += 0.01 * (e.clientX - drag[0]);
  S.pitch = Math.max(-1.4, Math.min(1.4, S.pitch + 0.01 * (e.clientY - drag[1])));
  drag = [e.clientX, e.clientY]; draw();
};
cv.onwheel = e => { e.preventDefault(); S.zoom *= e.deltaY > 0 ? 1.1 : 1 / 1.1; draw(); };
const legend = document.getElementById('legend');
D.tracks.forEach(tr => {
  const s = document.createElement('span');
  s.innerHTML = '<b style="color:' + tr.color + '">&#9632;</b> ' + tr.name + ' &nbsp; ';
  legend.appendChild(s);
});

function differs(a, i) { return Math.abs(a[i] - BG[0]) + Math.abs(a[i + 1] - BG[1]) + Math.abs(a[i + 2] - BG[2]) > 60; }
// Frames in which every joint of every track projects inside the canvas, in the current mode, and
// the smallest over the largest drawn height of the first track (a walker that shrinks away is small).
function frames_inside() {
  let inside = 0, lo = Infinity, hi = 0;
  for (let t = 0; t < T; t++) {
    S.frame = t;
    let ok = true;
    D.tracks.forEach((tr, k) => {
      let top = Infinity, bottom = -Infinity;
      for (let j = 0; j < J; j++) {
        const s = project(at(k, t, j), k);
        if (!(s[2] > 0.05 && s[0] >= 0 && s[0] < cv.width && s[1] >= 0 && s[1] < cv.height)) ok = false;
        top = Math.min(top, s[1]); bottom = Math.max(bottom, s[1]);
      }
      if (k === 0) { lo = Math.min(lo, bottom - top); hi = Math.max(hi, bottom - top); }
    });
    inside += ok;
  }
  return [inside, hi > 0 ? lo / hi : 0];
}

if (location.hash.indexOf('selftest') >= 0) {
  // Headless check: the skeleton must draw, moving the slider must change the picture, the
  // subject must stay inside the canvas, and marks, grid and camera inset must show.
  S.playing = false;
  S.frame = 0; draw();
  const w = cv.width, h = cv.height, a = g.getImageData(0, 0, w, h).data;
  let drawn = 0, grid_pixels = 0;
  for (let y = h / 4; y < 3 * h / 4; y++) for (let x = w / 4; x < 3 * w / 4; x++) if (differs(a, 4 * (y * w + x))) drawn++;
  for (let i = 0; i < a.length; i += 4) if (a[i] === 216 && a[i + 1] === 216 && a[i + 2] === 216) grid_pixels++;
  slider.value = Math.floor(T / 2);
  slider.dispatchEvent(new Event('input'));
  const b = g.getImageData(0, 0, w, h).data;
  let changed = 0;
  for (let i = 0; i < a.length; i += 4) if (a[i] !== b[i] || a[i + 1] !== b[i + 1] || a[i + 2] !== b[i + 2]) changed++;
  const frame_after = S.frame;
  const [inside_follow, size_follow] = frames_inside();
  S.follow = false;
  const [inside_whole, size_whole] = frames_inside();
  S.follow = true;
  let mark_pixels = 0;
  if (D.marks.length) {
    S.frame = D.marks[0][0]; draw();
    const c = g.getImageData(0, 0, w, 40).data;
    for (let i = 0; i < c.length; i += 4) if (c[i] === 225 && c[i + 1] === 87 && c[i + 2] === 89) mark_pixels++;
  }
  let axes_pixels = 0;
  S.axes = true; S.frame = 0; draw();
  const ax = g.getImageData(0, 0, w, h).data;
  for (let i = 0; i < ax.length; i += 4) if (ax[i] === 214 && ax[i + 1] === 39 && ax[i + 2] === 40) axes_pixels++;
  S.axes = false;
  let surface_pixels = 0;
  for (let i = 0; i < a.length; i += 4) if (a[i] === 160 && a[i + 1] === 120 && a[i + 2] === 90) surface_pixels++;
  let camera_pixels = 0;
  if (gi) {
    S.frame = 0; draw();
    const c = gi.getImageData(0, 0, inset.width, inset.height).data;
    for (let i = 0; i < c.length; i += 4) if (c[i] < 200 || c[i + 1] < 200 || c[i + 2] < 200) camera_pixels++;
  }
  document.getElementById('selftest').textContent = JSON.stringify({
    frames: T, tracks: D.tracks.length, drawn_center_pixels: drawn, changed_pixels: changed, frame_after: frame_after,
    inside_follow: inside_follow, inside_whole: inside_whole, size_ratio_follow: size_follow, size_ratio_whole: size_whole,
    grid_pixels: grid_pixels, marks: D.marks.length,
    timeline_bands: bands.children.length, mark_pixels: mark_pixels, camera_pixels: camera_pixels, axes_pixels: axes_pixels,
    surface_points: D.surface.length / 3, surface_pixels: surface_pixels});
} else {
  draw();
  requestAnimationFrame(tick);
}
