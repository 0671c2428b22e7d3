// The offline viewer page (host/report/viewer.hpp): JSON data inline, canvas 2-D perspective view.
#include "host/report/viewer.hpp"

#include <cstdio>

#include "host/report/plots.hpp"
#include "kernels/error.hpp"

namespace nrmf::report {

namespace {

// Millimetre precision keeps a 10-second clip with three skeletons near 0.5 MB.
std::string scene_json(const Scene& s) {
  std::string o = "{\"fps\":" + std::to_string(s.fps) + ",\"parents\":[";
  for (size_t j = 0; j < s.parents.size(); ++j) {
    if (j) o += ',';
    o += std::to_string(s.parents[j]);
  }
  o += "],\"feet\":[";
  for (size_t j = 0; j < s.feet.size(); ++j) {
    if (j) o += ',';
    o += std::to_string(s.feet[j]);
  }
  o += "],\"tracks\":[";
  char b[64];
  for (size_t k = 0; k < s.tracks.size(); ++k) {
    const Track& t = s.tracks[k];
    o += std::string(k ? "," : "") + "{\"name\":\"" + escape(t.name) + "\",\"color\":\"" + escape(t.color) + "\",\"p\":[";
    for (size_t i = 0; i < t.joints.size(); ++i) {
      std::snprintf(b, sizeof b, "%s%.3f,%.3f,%.3f", i ? "," : "", t.joints[i].x(), t.joints[i].y(), t.joints[i].z());
      o += b;
    }
    o += "]}";
  }
  return o + "]}";
}

const char* kScript = R"JS(
'use strict';
const D = JSON.parse(document.getElementById('data').textContent);
const J = D.parents.length, T = D.tracks[0].p.length / (3 * J);
const cv = document.getElementById('view'), g = cv.getContext('2d');
const slider = document.getElementById('frame'), label = document.getElementById('label');
const play = document.getElementById('play'), layout = document.getElementById('layout');
slider.max = T - 1;
const S = {frame: 0, playing: true, yaw: 0.6, pitch: 0.35, dist: 4.5, side: false, last: 0, acc: 0};
const BG = [248, 248, 248];

function at(k, t, j) { const p = D.tracks[k].p, i = 3 * (t * J + j); return [p[i], p[i + 1], p[i + 2]]; }

// The scene's centre and floor, from every joint of every track.
let cx = 0, cz = 0, n = 0, floor = Infinity, roof = -Infinity;
for (const tr of D.tracks) for (let i = 0; i < tr.p.length; i += 3) {
  cx += tr.p[i]; cz += tr.p[i + 2]; n++; floor = Math.min(floor, tr.p[i + 1]); roof = Math.max(roof, tr.p[i + 1]);
}
cx /= n; cz /= n;
const cy = (floor + roof) / 2;
S.dist = Math.max(2.5, 1.7 * (roof - floor) + 1.2);

function offset(k) { return S.side ? (k - (D.tracks.length - 1) / 2) * 1.2 : 0; }

function project(p, k) {
  const x = p[0] - cx + offset(k), y = p[1] - cy, z = p[2] - cz;
  const c = Math.cos(S.yaw), s = Math.sin(S.yaw);
  const x1 = c * x + s * z, z1 = -s * x + c * z;
  const cp = Math.cos(S.pitch), sp = Math.sin(S.pitch);
  const y2 = cp * y - sp * z1, z2 = sp * y + cp * z1 + S.dist;
  const f = 1.2 * Math.min(cv.width, cv.height);
  return [cv.width / 2 + f * x1 / z2, cv.height / 2 - f * y2 / z2, z2];
}

function line(a, b, color, w) {
  if (a[2] <= 0.05 || b[2] <= 0.05) return;
  g.strokeStyle = color; g.lineWidth = w;
  g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke();
}

function grid() {
  for (let v = -3; v <= 3.001; v += 0.5) {
    line(project([cx + v, floor, cz - 3], 0), project([cx + v, floor, cz + 3], 0), '#d8d8d8', 1);
    line(project([cx - 3, floor, cz + v], 0), project([cx + 3, floor, cz + v], 0), '#d8d8d8', 1);
  }
}

// A foot is in contact when it is within 5 cm of the floor and moves slower than 0.3 m/s.
function contact(k, t, j) {
  const p = at(k, t, j), q = at(k, Math.min(T - 1, t + 1), j);
  const v = Math.hypot(q[0] - p[0], q[1] - p[1], q[2] - p[2]) * D.fps;
  return p[1] - floor < 0.05 && v < 0.3;
}

function draw() {
  const t = S.frame;
  g.fillStyle = 'rgb(' + BG.join(',') + ')';
  g.fillRect(0, 0, cv.width, cv.height);
  grid();
  D.tracks.forEach((tr, k) => {
    for (let j = 1; j < J; j++) line(project(at(k, t, D.parents[j]), k), project(at(k, t, j), k), tr.color, 3);
    g.fillStyle = tr.color;
    for (let j = 0; j < J; j++) {
      const s = project(at(k, t, j), k);
      if (s[2] > 0.05) { g.beginPath(); g.arc(s[0], s[1], 2.5, 0, 2 * Math.PI); g.fill(); }
    }
    for (const j of D.feet) if (contact(k, t, j)) {
      const p = at(k, t, j), s = project([p[0], floor, p[2]], k);
      g.fillStyle = '#f28e2b'; g.beginPath(); g.arc(s[0], s[1], 5, 0, 2 * Math.PI); g.fill();
    }
  });
  slider.value = t;
  label.textContent = 'frame ' + t + ' / ' + (T - 1) + '  (' + (t / D.fps).toFixed(2) + ' s)';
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

play.onclick = () => { S.playing = !S.playing; play.textContent = S.playing ? 'pause' : 'play'; };
layout.onclick = () => { S.side = !S.side; layout.textContent = S.side ? 'overlay' : 'side by side'; draw(); };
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
cv.onwheel = e => { e.preventDefault(); S.dist *= e.deltaY > 0 ? 1.1 : 1 / 1.1; draw(); };
const legend = document.getElementById('legend');
D.tracks.forEach(tr => {
  const s = document.createElement('span');
  s.innerHTML = '<b style="color:' + tr.color + '">&#9632;</b> ' + tr.name + ' &nbsp; ';
  legend.appendChild(s);
});

if (location.hash.indexOf('selftest') >= 0) {
  // Headless check: the skeleton must draw, and moving the slider must change the picture.
  S.playing = false;
  S.frame = 0; draw();
  const w = cv.width, h = cv.height, a = g.getImageData(0, 0, w, h).data;
  let drawn = 0;
  for (let y = h / 4; y < 3 * h / 4; y++) for (let x = w / 4; x < 3 * w / 4; x++) {
    const i = 4 * (y * w + x);
    if (Math.abs(a[i] - BG[0]) + Math.abs(a[i + 1] - BG[1]) + Math.abs(a[i + 2] - BG[2]) > 60) drawn++;
  }
  slider.value = Math.floor(T / 2);
  slider.dispatchEvent(new Event('input'));
  const b = g.getImageData(0, 0, w, h).data;
  let changed = 0;
  for (let i = 0; i < a.length; i += 4) if (a[i] !== b[i] || a[i + 1] !== b[i + 1] || a[i + 2] !== b[i + 2]) changed++;
  document.getElementById('selftest').textContent =
      JSON.stringify({frames: T, tracks: D.tracks.length, drawn_center_pixels: drawn, changed_pixels: changed, frame_after: S.frame});
} else {
  draw();
  requestAnimationFrame(tick);
}
)JS";

}  // namespace

Scene body_scene(const Skeleton& skeleton, std::string title, std::string note, std::vector<Track> tracks) {
  Scene s;
  s.title = std::move(title);
  s.note = std::move(note);
  s.parents = skeleton.parents;
  for (const char* foot : {"left_ankle", "right_ankle", "left_foot", "right_foot"})
    if (skeleton.index_of(foot) >= 0) s.feet.push_back(skeleton.index_of(foot));
  s.tracks = std::move(tracks);
  return s;
}

std::string viewer_html(const Scene& s) {
  if (s.tracks.empty() || s.parents.empty()) throw Error("viewer: nothing to show");
  for (const Track& t : s.tracks)
    if (t.joints.size() != s.tracks[0].joints.size() || t.joints.size() % s.parents.size())
      throw Error("viewer: tracks must hold the same whole number of frames");
  return "<!doctype html><html><head><meta charset=\"utf-8\"><title>" + escape(s.title) +
         "</title><style>body{font-family:sans-serif;margin:1em;background:#fff}canvas{border:1px solid #ccc;cursor:grab}"
         "#controls{margin:.5em 0}#frame{width:560px;vertical-align:middle}button{margin-right:.5em}</style></head><body><h2>" +
         escape(s.title) + "</h2><p>" + escape(s.note) +
         "</p><div id=\"legend\"></div><canvas id=\"view\" width=\"800\" height=\"520\"></canvas><div id=\"controls\">"
         "<button id=\"play\">pause</button><button id=\"layout\">side by side</button><input id=\"frame\" type=\"range\" min=\"0\" "
         "value=\"0\"> <span id=\"label\"></span></div><p style=\"color:#666\">Drag to orbit, wheel to zoom. Orange discs: foot "
         "contacts (within 5 cm of the floor, slower than 0.3 m/s).</p><pre id=\"selftest\"></pre>"
         "<script type=\"application/json\" id=\"data\">" +
         scene_json(s) + "</script><script>" + kScript + "</script></body></html>\n";
}

}  // namespace nrmf::report
