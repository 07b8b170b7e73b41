// The page of `cmg view` (docs/viewer.md): the scene (three.js), the timeline and, when the
// replay report was found, the clearance plot. Data: the JSON of <script id="cmg-data">.
import {
  Box3, BufferAttribute, BufferGeometry, Color, DoubleSide, Group, Line, LineBasicMaterial, LineSegments,
  MathUtils, Matrix4, Mesh, PerspectiveCamera, Points, PointsMaterial, Quaternion, RawShaderMaterial,
  Scene, Sphere, Vector3, WebGLRenderer,
} from 'three';  // viewer/three-imports.js exports these

const timings = { module_start: performance.now() };
const data = JSON.parse(document.getElementById('cmg-data').textContent);
timings.data_parsed = performance.now();
const $ = (id) => document.getElementById(id);

function decode(base64, Type) {  // little-endian binary, base64 (app/cmd_view.cpp)
  const text = atob(base64), bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  return new Type(bytes.buffer);
}
const fmt = (v, d = 4) => (v === null || v === undefined ? '-' : Number(v).toFixed(d));
const poseMatrix = (p) => new Matrix4().compose(
  new Vector3(p[0], p[1], p[2]), new Quaternion(p[3], p[4], p[5], p[6]),
  new Vector3(1, 1, 1));

// Lerp of position and slerp of orientation, as models/pose.h `interpolate`.
function poseAt(poses, s) {
  const i = Math.max(0, Math.min(poses.length - 1, Math.floor(s)));
  const j = Math.min(poses.length - 1, i + 1), t = Math.min(1, Math.max(0, s - i));
  const a = poses[i], b = poses[j];
  const q = new Quaternion(a[3], a[4], a[5], a[6]).slerp(new Quaternion(b[3], b[4], b[5], b[6]), t);
  return [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]), q.x, q.y, q.z, q.w];
}

// ---- scene
const host = $('scene');
// The canvas has its final size before the context exists: resizing it later reallocates the
// (multisampled) drawing buffer.
const canvas = document.createElement('canvas');
const sizeCanvas = () => {
  const ratio = window.devicePixelRatio || 1;
  canvas.style.width = `${host.clientWidth}px`; canvas.style.height = `${host.clientHeight}px`;
  if (canvas.width !== Math.floor(host.clientWidth * ratio)) canvas.width = Math.floor(host.clientWidth * ratio);
  if (canvas.height !== Math.floor(host.clientHeight * ratio)) canvas.height = Math.floor(host.clientHeight * ratio);
};
sizeCanvas();
host.appendChild(canvas);
const renderer = new WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
const scene = new Scene();
scene.background = new Color(0x1d2127);
const camera = new PerspectiveCamera(35, 1, 1e-3, 1e3);

function meshGeometry(m) {
  const g = new BufferGeometry();
  g.setAttribute('position', new BufferAttribute(decode(m.positions, Float32Array), 3));
  g.setIndex(new BufferAttribute(decode(m.indices, Uint32Array), 1));
  g.computeVertexNormals();
  return g;
}
// One small shader program for both parts, in place of three's lit materials (no lights to set
// up, a short program to compile): the sRGB colour lit by a light beside the camera, both faces
// alike.
const surfaceVertex = `precision highp float;
uniform mat4 modelViewMatrix, projectionMatrix;
uniform mat3 normalMatrix;
attribute vec3 position, normal;
varying vec3 viewNormal;
void main() {
  viewNormal = normalMatrix * normal;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;
const surfaceFragment = `precision highp float;
uniform vec3 colour;
uniform float opacity;
varying vec3 viewNormal;
void main() {
  vec3 n = normalize(gl_FrontFacing ? viewNormal : -viewNormal);
  float lit = 0.45 + 0.6 * max(0.0, dot(n, normalize(vec3(0.35, 0.55, 1.0))));
  gl_FragColor = vec4(colour * min(lit, 1.0), opacity);
}`;
const surface = (hex, opacity) => new RawShaderMaterial({
  vertexShader: surfaceVertex, fragmentShader: surfaceFragment, side: DoubleSide, transparent: opacity < 1,
  uniforms: { colour: { value: [(hex >> 16) / 255, ((hex >> 8) & 255) / 255, (hex & 255) / 255] }, opacity: { value: opacity } } });
const staticMesh = new Mesh(meshGeometry(data.static), surface(0x8ca1bf, 0.85));
const movingMesh = new Mesh(meshGeometry(data.moving), surface(0xf2801f, 1));
movingMesh.matrixAutoUpdate = false;
scene.add(staticMesh, movingMesh);
const centroidLocal = new Vector3(...data.moving_centroid);
const centroidAt = (p) => centroidLocal.clone().applyMatrix4(poseMatrix(p));

const path = data.path;  // poses, x y z qx qy qz qw (input units), or null
const tree = data.tree;  // {parents, poses} or undefined
const trace = new Group();
scene.add(trace);
if (path) {
  const pts = path.map(centroidAt);
  trace.add(new Line(new BufferGeometry().setFromPoints(pts),
    new LineBasicMaterial({ color: 0xffe27a })));
}

// Tree: every node's moving-part centroid, coloured by insertion order or depth.
let treePoints = null, treeEdges = null, depth = null;
function ramp(t) {  // dark blue -> teal -> green -> yellow, as the tree picture
  const stops = [[0.15, 0.2, 0.55], [0.1, 0.55, 0.6], [0.3, 0.75, 0.3], [0.98, 0.9, 0.2]];
  const x = Math.min(0.999, Math.max(0, t)) * (stops.length - 1), i = Math.floor(x), f = x - i;
  return stops[i].map((v, k) => v + f * (stops[i + 1][k] - v));
}
function colourTree(byDepth) {
  const n = tree.parents.length, maxDepth = Math.max(1, ...depth);
  const colours = new Float32Array(3 * n);
  for (let i = 0; i < n; ++i) colours.set(ramp(byDepth ? depth[i] / maxDepth : i / Math.max(1, n - 1)), 3 * i);
  treePoints.geometry.setAttribute('color', new BufferAttribute(colours, 3));
  const edgeColours = new Float32Array(6 * n);
  for (let i = 0; i < n; ++i) { edgeColours.set(colours.subarray(3 * i, 3 * i + 3), 6 * i); edgeColours.set(colours.subarray(3 * i, 3 * i + 3), 6 * i + 3); }
  treeEdges.geometry.setAttribute('color', new BufferAttribute(edgeColours, 3));
}
if (tree) {
  const n = tree.parents.length;
  depth = new Array(n);
  const centres = tree.poses.map(centroidAt);
  const edge = new Float32Array(6 * n);
  for (let i = 0; i < n; ++i) {
    const p = tree.parents[i];
    depth[i] = p < 0 ? 0 : depth[p] + 1;
    const a = centres[i], b = centres[p < 0 ? i : p];
    edge.set([b.x, b.y, b.z, a.x, a.y, a.z], 6 * i);
  }
  treePoints = new Points(new BufferGeometry().setFromPoints(centres),
    new PointsMaterial({ size: 4 * (window.devicePixelRatio || 1), sizeAttenuation: false, vertexColors: true, depthTest: false }));
  treePoints.renderOrder = 2;  // drawn over the parts: the nodes of a tight search lie inside them
  const eg = new BufferGeometry();
  eg.setAttribute('position', new BufferAttribute(edge, 3));
  treeEdges = new LineSegments(eg, new LineBasicMaterial({ vertexColors: true, transparent: true, opacity: 0.45, depthTest: false }));
  treeEdges.renderOrder = 1;
  staticMesh.material.uniforms.opacity.value = 0.5;
  colourTree(false);
  scene.add(treePoints, treeEdges);
}

// Contact points at the path pose nearest the slider (from the oracle, docs/viewer.md).
const contacts = data.contacts;
const contactPoints = contacts ? decode(contacts.points, Float32Array) : null;
const contactCloud = new Points(new BufferGeometry(),
  new PointsMaterial({ color: 0xff1a1a, size: 6 * (window.devicePixelRatio || 1), sizeAttenuation: false, depthTest: false }));
contactCloud.renderOrder = 2;
scene.add(contactCloud);

// ---- camera: fitted to the static part and the motion; own orbit / pan / zoom
const box = new Box3().setFromObject(staticMesh);
movingMesh.geometry.computeBoundingSphere();
const movingRadius = movingMesh.geometry.boundingSphere.center.distanceTo(centroidLocal) + movingMesh.geometry.boundingSphere.radius;
for (const p of [data.start, data.goal, ...(path || []), ...(tree ? tree.poses : [])]) box.expandByPoint(centroidAt(p));
const reach = box.clone();  // the whole moving part at the first and last poses, not only its centroid
for (const p of [data.start, data.goal, ...(path ? [path[0], path[path.length - 1]] : [])])
  reach.union(new Box3().setFromCenterAndSize(centroidAt(p), new Vector3().setScalar(2 * movingRadius)));
box.copy(reach);
const sphere = box.getBoundingSphere(new Sphere());
const view = { target: sphere.center.clone(), radius: sphere.radius / Math.sin(MathUtils.degToRad(17.5)) * 1.05,
  azimuth: MathUtils.degToRad(35), elevation: MathUtils.degToRad(25) };
function placeCamera() {
  const ce = Math.cos(view.elevation);
  const dir = new Vector3(ce * Math.cos(view.azimuth), ce * Math.sin(view.azimuth), Math.sin(view.elevation));
  camera.up.set(0, 0, 1);
  camera.position.copy(view.target).addScaledVector(dir, view.radius);
  camera.near = view.radius / 100; camera.far = view.radius * 100;
  camera.lookAt(view.target);
  camera.updateProjectionMatrix(); camera.updateMatrixWorld();
}
let drag = null;
renderer.domElement.addEventListener('contextmenu', (e) => e.preventDefault());
renderer.domElement.addEventListener('pointerdown', (e) => {
  drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey };
  renderer.domElement.setPointerCapture(e.pointerId);
});
renderer.domElement.addEventListener('pointerup', () => { drag = null; });
renderer.domElement.addEventListener('pointermove', (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag.x = e.clientX; drag.y = e.clientY;
  if (drag.pan) {
    const scale = 2 * view.radius * Math.tan(MathUtils.degToRad(camera.fov / 2)) / host.clientHeight;
    const right = new Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
    const up = new Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
    view.target.addScaledVector(right, -dx * scale).addScaledVector(up, dy * scale);
  } else {
    view.azimuth -= dx * 0.008;
    view.elevation = Math.max(-1.55, Math.min(1.55, view.elevation + dy * 0.008));
  }
  placeCamera(); draw();
});
renderer.domElement.addEventListener('wheel', (e) => {
  e.preventDefault();
  view.radius *= Math.exp(e.deltaY * 0.001);
  placeCamera(); draw();
}, { passive: false });

// ---- timeline: a path parameter s in [0, poses - 1], or a node count for a tree
const slider = $('slider');
const count = path ? path.length : 0;
const nodes = tree ? tree.parents.length : 0;
const steps = tree ? Math.max(1, nodes - 1) : Math.max(1, Math.min(4000, 10 * (count - 1)));
slider.max = String(steps);
let param = 0;  // s, or the newest node shown
const replay = data.replay;
const plotCanvas = $('plot-canvas'), cursor = $('cursor');
if (!replay) document.body.classList.add('no-plot');

function showPose(p) {
  movingMesh.matrix.copy(poseMatrix(p));
  movingMesh.matrixWorldNeedsUpdate = true;
  const q = new Quaternion(p[3], p[4], p[5], p[6]);
  const angle = 2 * Math.acos(Math.min(1, Math.abs(q.w)));
  $('pose').textContent =
    `position   ${fmt(p[0], 5)} ${fmt(p[1], 5)} ${fmt(p[2], 5)}  ${data.units || ''}\n` +
    `quaternion ${fmt(p[3], 5)} ${fmt(p[4], 5)} ${fmt(p[5], 5)} ${fmt(p[6], 5)}  (x y z w; ${fmt(MathUtils.radToDeg(angle), 2)} deg)`;
}

function nearestReplay(s) {  // index of the replay pose nearest path parameter s
  let lo = 0, hi = replay.s.length - 1;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (replay.s[mid] <= s) lo = mid; else hi = mid; }
  return Math.abs(replay.s[hi] - s) < Math.abs(replay.s[lo] - s) ? hi : lo;
}

function update() {
  if (tree) {
    const k = Math.round(param);
    treePoints.geometry.setDrawRange(0, k + 1);
    treeEdges.geometry.setDrawRange(0, 2 * (k + 1));
    showPose(tree.poses[k]);
    $('where').textContent = `node ${k + 1} of ${nodes}, depth ${depth[k]}, parent ${tree.parents[k]}`;
    $('values').textContent = '';
  } else {
    const s = param;
    showPose(poseAt(path, s));
    const near = Math.round(s);
    $('where').textContent = `pose ${fmt(s, 2)} of ${count - 1}`;
    let values = '';
    if (replay) {
      const r = nearestReplay(s);
      values += `clearance  sdf ${fmt(replay.sdf[r], 5)}  fcl ${fmt(replay.fcl[r], 5)}  mujoco ${fmt(replay.mujoco[r], 5)}  ` +
        `(delta ${replay.delta}, normalized units; replay pose ${r})\n`;
    }
    if (contacts) {
      const a = contacts.first[near], b = contacts.first[near + 1];
      const g = new BufferGeometry();
      g.setAttribute('position', new BufferAttribute(contactPoints.slice(3 * a, 3 * b), 3));
      contactCloud.geometry.dispose();
      contactCloud.geometry = g;
      values += `contacts   ${b - a} shown at path pose ${near} (at most ${contacts.per_pose_limit} a pose)`;
    }
    $('values').textContent = values;
  }
  if (replay) cursor.style.left = `${plotX(param)}px`;
  draw();
}
slider.addEventListener('input', () => { param = Number(slider.value) / steps * (tree ? steps : count - 1); playing && pause(); update(); });

let playing = false, last = 0;
function frame(t) {
  if (!playing) return;
  const dt = last ? (t - last) / 1000 : 0; last = t;
  const end = tree ? nodes - 1 : count - 1;
  param = Math.min(end, param + dt * Number($('speed').value) * end / 10);  // whole run in 10 s at 1x
  slider.value = String(Math.round(param / Math.max(1e-12, end) * steps));
  update();
  if (param >= end) pause(); else requestAnimationFrame(frame);
}
function play() {
  const end = tree ? nodes - 1 : count - 1;
  if (param >= end) param = 0;
  playing = true; last = 0; $('play').textContent = 'pause';
  requestAnimationFrame(frame);
}
function pause() { playing = false; $('play').textContent = 'play'; }
$('play').addEventListener('click', () => (playing ? pause() : play()));
window.addEventListener('keydown', (e) => { if (e.code === 'Space') { e.preventDefault(); playing ? pause() : play(); } });

// ---- clearance plot (replay report): SDF, FCL, MuJoCo against the path parameter
const margin = { left: 58, right: 12, top: 8, bottom: 18 };
let yRange = [0, 1];
function plotX(s) {
  const w = plotCanvas.clientWidth - margin.left - margin.right;
  return margin.left + w * s / Math.max(1, count - 1);
}
function plotY(v) {
  const h = plotCanvas.clientHeight - margin.top - margin.bottom;
  return margin.top + h * (yRange[1] - v) / (yRange[1] - yRange[0]);
}
const series = [['sdf', '#5aa0ff', 'SDF'], ['fcl', '#6cd17a', 'FCL'], ['mujoco', '#d67cf0', 'MuJoCo']];
let deepPoses = [];
if (replay) {
  const all = series.flatMap(([k]) => replay[k]).filter((v) => v !== null).sort((a, b) => a - b);
  const d = replay.delta;
  const lo = Math.min(-1.5 * d, all.length ? all[0] : 0);
  // Tight poses matter: the top is 1.5 x the median clearance, within [4 delta, 95th percentile].
  const at = (f) => (all.length ? all[Math.floor(f * (all.length - 1))] : d);
  const hi = Math.max(4 * d, Math.min(1.5 * at(0.5), at(0.95)));
  yRange = [lo, hi];
  for (let i = 0; i < replay.s.length; ++i) {
    const v = Math.min(...series.map(([k]) => replay[k][i]).filter((x) => x !== null));
    if (v < -replay.deep_fraction * d) deepPoses.push(i);
  }
  $('legend').innerHTML = series.map(([, c, n]) => `<span style="color:${c}">&#9632; ${n}</span>`).join('') +
    `<span style="color:#ff5050">&#9632; -delta, deeper than ${replay.deep_fraction} delta</span>` +
    `<span style="color:#ffd23f">&#9632; disagreement</span>`;
}
function drawPlot() {
  const dpr = window.devicePixelRatio || 1;
  plotCanvas.width = plotCanvas.clientWidth * dpr; plotCanvas.height = plotCanvas.clientHeight * dpr;
  const c = plotCanvas.getContext('2d');
  c.setTransform(dpr, 0, 0, dpr, 0, 0);
  c.clearRect(0, 0, plotCanvas.clientWidth, plotCanvas.clientHeight);
  const x0 = margin.left, x1 = plotCanvas.clientWidth - margin.right, top = margin.top, bottom = plotCanvas.clientHeight - margin.bottom;
  c.font = '11px system-ui, sans-serif'; c.fillStyle = '#99a';
  const hline = (v, colour, label, dash) => {
    c.strokeStyle = colour; c.setLineDash(dash); c.beginPath(); c.moveTo(x0, plotY(v)); c.lineTo(x1, plotY(v)); c.stroke();
    c.setLineDash([]); c.fillStyle = colour; c.fillText(label, 4, plotY(v) + 4);
  };
  hline(0, '#777', '0', [4, 4]);
  hline(-replay.delta, '#ff5050', `-${replay.delta}`, [6, 3]);
  hline(yRange[1], '#555', `${fmt(yRange[1], 3)}+`, []);
  for (let k = 2; k * replay.delta < yRange[1]; k *= 2) hline(k * replay.delta, '#3a3f48', `${k} delta`, [2, 4]);
  c.save(); c.beginPath(); c.rect(x0, top, x1 - x0, bottom - top); c.clip();
  for (const [key, colour] of series) {
    c.strokeStyle = colour; c.lineWidth = 1.2; c.beginPath();
    let pen = false;
    for (let i = 0; i < replay.s.length; ++i) {
      const v = replay[key][i];
      if (v === null) { pen = false; continue; }
      pen ? c.lineTo(plotX(replay.s[i]), plotY(v)) : c.moveTo(plotX(replay.s[i]), plotY(v));
      pen = true;
    }
    c.stroke();
  }
  c.restore();
  c.fillStyle = '#ff5050';
  for (const i of deepPoses) c.fillRect(plotX(replay.s[i]) - 1, bottom + 2, 2, 6);
  c.fillStyle = '#ffd23f';
  for (const i of replay.disagree) c.fillRect(plotX(replay.s[i]) - 1, top, 2, 6);
  c.fillStyle = '#99a';
  c.fillText(`clearance (normalized units; clipped above the top line) along the path, poses 0-${count - 1}; ${deepPoses.length} poses deeper than ` +
    `${replay.deep_fraction} delta, ${replay.disagree.length} disagreements; verdict ${replay.verdict}`, x0 + 4, bottom + 14);
}
function plotSeek(e) {
  const r = plotCanvas.getBoundingClientRect();
  const w = r.width - margin.left - margin.right;
  param = Math.max(0, Math.min(count - 1, (e.clientX - r.left - margin.left) / w * (count - 1)));
  slider.value = String(Math.round(param / Math.max(1, count - 1) * steps));
  pause(); update();
}
if (replay) {
  plotCanvas.addEventListener('pointerdown', (e) => { plotSeek(e); plotCanvas.setPointerCapture(e.pointerId); });
  plotCanvas.addEventListener('pointermove', (e) => { if (e.buttons) plotSeek(e); });
}

// ---- text, layout, drawing
const mesh = (m) => `${m.triangles_shown} of ${m.triangles_total} triangles (${m.reduction})`;
$('title').textContent = `${data.title}: ${data.input_file}` + (tree ? ` (tree, ${nodes} nodes${path ? ', with its path' : ''})` : ` (${count} poses)`);
$('meshes').textContent = `static: ${mesh(data.static)}; moving: ${mesh(data.moving)}` +
  (contacts ? `; contact points of the SDF oracle: ${contacts.shown} shown of ${contacts.found}` : '');
if (tree) {
  const pick = document.createElement('select');
  pick.innerHTML = '<option value="order">colour: insertion order</option><option value="depth">colour: depth</option>';
  pick.addEventListener('change', () => { colourTree(pick.value === 'depth'); draw(); });
  $('controls').insertBefore(pick, $('where'));
}
function draw() { renderer.render(scene, camera); }
function layoutScene() {
  sizeCanvas();
  renderer.setViewport(0, 0, canvas.width, canvas.height);  // device pixels: three's pixel ratio stays 1
  camera.aspect = host.clientWidth / Math.max(1, host.clientHeight);
  placeCamera();
}
function layoutPlot() {
  if (!replay) return;
  drawPlot();
  cursor.style.left = `${plotX(param)}px`;
}
window.addEventListener('resize', () => { layoutScene(); layoutPlot(); draw(); });
// The first frame is the scene alone (update() draws it); the plot is drawn right after.
layoutScene();
update();
{  // a pixel read waits until the frame is drawn, so the timing covers the GPU's work too
  const gl = renderer.getContext();
  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
}
timings.first_frame = performance.now();
setTimeout(() => {
  layoutPlot();
  timings.plot_drawn = performance.now();
  window.cmgViewer.ready = true;
});

// For tests and scripting: set the timeline, project points, read the plot's cursor.
window.cmgViewer = {
  data,
  setParam(v) { param = v; pause(); slider.value = String(Math.round(v / Math.max(1e-12, tree ? nodes - 1 : count - 1) * steps)); update(); },
  poseAt: (s) => poseAt(path, s),
  // A world point -> CSS pixels in the scene canvas, and the camera's matrices.
  project(p) { const v = new Vector3(...p).project(camera); return [(v.x + 1) / 2 * host.clientWidth, (1 - v.y) / 2 * host.clientHeight]; },
  cursorX: () => parseFloat(cursor.style.left),
  plotRange: () => [plotX(0), plotX(count - 1)],
  shownNodes: () => (treePoints ? treePoints.geometry.drawRange.count : 0),
  show(parts) { for (const [k, o] of Object.entries({ trace, contacts: contactCloud, tree: treePoints, edges: treeEdges, static: staticMesh })) if (k in parts && o) o.visible = parts[k]; draw(); },
  timings,  // ms since navigation: the page script started, its data parsed, the first frame and the plot drawn
  ready: false,  // true once the first frame and the plot are drawn
};
