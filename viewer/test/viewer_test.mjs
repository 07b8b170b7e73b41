// Browser test of `cmg view` (registered in CTest as viewer_browser): headless Chromium opens
// the written pages from disk. Checks: no console error, no network request; moving the
// slider from start to goal moves the moving part's pixels as the path moves it; the plot's
// cursor follows; the pose panel's numbers; contact points drawn at the poses that have them;
// play and pause; orbit, zoom and pan; a tree file shows its nodes. Exit 77 (CTest: skipped)
// without chromium or playwright-core.
// Usage: node viewer_test.mjs CMG_EXECUTABLE SOURCE_DIR WORK_DIR
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { decodePng } from './png.mjs';

const [cmg, source, work] = process.argv.slice(2).map((a) => path.resolve(a));
const chromiumPath = ['/usr/bin/chromium', '/usr/bin/chromium-browser'].find((p) => fs.existsSync(p));
let chromium;
try {
  ({ chromium } = createRequire(path.join(source, 'viewer', 'package.json'))('playwright-core'));
} catch (e) { console.log('SKIP: playwright-core is not installed (run scripts/install-deps.sh)'); process.exit(77); }
if (!chromiumPath) { console.log('SKIP: chromium is not installed (run scripts/install-deps.sh)'); process.exit(77); }

let failures = 0;
function check(ok, what) { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) ++failures; }
const run = (args) => execFileSync(cmg, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(work, { recursive: true });
const scene = path.join(source, 'scenes', 'peg_in_hole.json');
const setup = ['--sdf-resolution', '64', '--samples', '2000', '--no-cache'];

// The problem's start and goal, from a page written for a one-pose path.
const line = (p) => p.map((v) => v.toPrecision(17)).join(' ');
fs.writeFileSync(path.join(work, 'probe.path'), '0 0 0 0 0 0 1\n');
run(['view', path.join(work, 'probe.path'), '--problem', scene, '--contacts', '0', '--out', path.join(work, 'probe.html')]);
const pageData = (file) => JSON.parse(fs.readFileSync(file, 'utf8').match(/<script type="application\/json" id="cmg-data">(.*?)<\/script>/s)[1]);
const { start, goal } = pageData(path.join(work, 'probe.html'));
// Lower the peg within delta of the hole's bottom (0.008 below the start: contact points), pull it
// out, swing it sideways turned 30 degrees about x, go to the goal (as the render tests).
const s15 = Math.sin(Math.PI / 12), c15 = Math.cos(Math.PI / 12);
const poses = [start, [start[0], start[1], start[2] - 0.007, ...start.slice(3)], [start[0], start[1], 1.9, ...start.slice(3)],
  [1.2, 0.8, 2.4, s15, 0, 0, c15], goal];
const pathFile = path.join(work, 'peg.path');
fs.writeFileSync(pathFile, poses.map(line).join('\n') + '\n');
fs.writeFileSync(pathFile + '.json', JSON.stringify({ format: 'cmg-path-1', problem_file: scene,
  setup: { sdf: { resolution: 64 }, samples: 2000 } }));
run(['replay', pathFile, '--report', path.join(work, 'peg.replay.json'), '--no-cache']);
run(['view', pathFile, '--out', path.join(work, 'peg.html'), ...setup]);

// A tree: 40 nodes rising out of the hole then drifting in x, each the child of the one before.
const treeFile = path.join(work, 'peg.tree');
const nodes = [];
for (let i = 0; i < 40; ++i) nodes.push(`${i - 1} ${line([start[0] + (i > 20 ? 0.05 * (i - 20) : 0), start[1], start[2] + Math.min(i, 20) * 0.05, ...start.slice(3)])}`);
fs.writeFileSync(treeFile, '# cmg tree: parent x y z qx qy qz qw\n' + nodes.join('\n') + '\n');
run(['view', treeFile, '--problem', scene, '--out', path.join(work, 'tree.html')]);

const browser = await chromium.launch({ executablePath: chromiumPath, args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
async function open(file) {
  const page = await browser.newPage({ viewport: { width: 1000, height: 760 } });
  const errors = [], requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => { if (!/^(blob|data):/.test(r.url()) && r.url() !== 'file://' + file) requests.push(r.url()); });
  await page.goto('file://' + file);
  await page.waitForFunction(() => window.cmgViewer && window.cmgViewer.ready, null, { timeout: 20000 });
  return { page, errors, requests };
}
// Centroid of the moving part's orange pixels (#f2801f lit: red high, green about half, blue low).
async function orangeCentroid(page) {
  const image = decodePng(await page.locator('#scene canvas').screenshot());
  let n = 0, sx = 0, sy = 0;
  for (let y = 0; y < image.height; ++y) for (let x = 0; x < image.width; ++x) {
    const i = 4 * (y * image.width + x), r = image.pixels[i], g = image.pixels[i + 1], b = image.pixels[i + 2];
    if (r > 90 && g > 0.3 * r && g < 0.72 * r && b < 0.35 * r) { ++n; sx += x + 0.5; sy += y + 0.5; }
  }
  return { n, x: sx / n, y: sy / n, width: image.width, height: image.height };
}
// The moving part's centroid at path pose p, rotated and moved in this script, then projected.
function centroidWorld(c, p) {
  const [x, y, z, qx, qy, qz, qw] = p;
  const t = [2 * (qy * c[2] - qz * c[1]), 2 * (qz * c[0] - qx * c[2]), 2 * (qx * c[1] - qy * c[0])];
  return [c[0] + qw * t[0] + (qy * t[2] - qz * t[1]) + x, c[1] + qw * t[1] + (qz * t[0] - qx * t[2]) + y,
    c[2] + qw * t[2] + (qx * t[1] - qy * t[0]) + z];
}

{
  const { page, errors, requests } = await open(path.join(work, 'peg.html'));
  const data = await page.evaluate(() => window.cmgViewer.data);
  check(data.replay && data.replay.s.length >= poses.length, `replay plot data: ${data.replay ? data.replay.s.length : 0} poses`);
  check(data.contacts && data.contacts.first.length === poses.length + 1, 'contact points per path pose');
  await page.evaluate(() => window.cmgViewer.show({ static: false, trace: false, contacts: false }));
  const seen = [];
  for (const s of [0, 1.5, poses.length - 1]) {
    await page.evaluate((v) => window.cmgViewer.setParam(v), s);
    const blob = await orangeCentroid(page);
    const pose = s === Math.floor(s) ? poses[s] : await page.evaluate((v) => window.cmgViewer.poseAt(v), s);
    const expected = await page.evaluate((p) => window.cmgViewer.project(p), centroidWorld(data.moving_centroid, pose));
    const error = Math.hypot(blob.x - expected[0], blob.y - expected[1]);
    check(blob.n > 200 && error < 0.01 * blob.height, `pose ${s}: ${blob.n} orange pixels, centroid (${blob.x.toFixed(1)}, ${blob.y.toFixed(1)}), projected (${expected[0].toFixed(1)}, ${expected[1].toFixed(1)}), off by ${error.toFixed(1)} px`);
    seen.push({ blob, expected });
    const cursor = await page.evaluate(() => {
      const c = document.getElementById('cursor').getBoundingClientRect(), p = document.getElementById('plot-canvas').getBoundingClientRect();
      return c.left - p.left;
    });
    seen[seen.length - 1].cursor = cursor;
  }
  const [a, , c] = seen;
  const moved = Math.hypot(c.blob.x - a.blob.x, c.blob.y - a.blob.y), projected = Math.hypot(c.expected[0] - a.expected[0], c.expected[1] - a.expected[1]);
  check(projected > 50 && Math.abs(moved / projected - 1) < 0.03, `start -> goal: pixels moved ${moved.toFixed(1)} px, the projected pose ${projected.toFixed(1)} px`);
  // The cursor spans the plot from its left margin to its right one, at the slider's fraction.
  const fraction = (seen[1].cursor - a.cursor) / (c.cursor - a.cursor);
  check(a.cursor < 80 && c.cursor > 800 && Math.abs(fraction - 1.5 / (poses.length - 1)) < 0.01, `plot cursor at ${seen.map((v) => v.cursor.toFixed(1)).join(', ')} px (fraction ${fraction.toFixed(3)})`);
  // The slider itself drives the pose: pressing End moves it to the goal.
  await page.evaluate(() => window.cmgViewer.setParam(0));
  await page.locator('#slider').focus();
  await page.keyboard.press('End');
  const end = await orangeCentroid(page);
  check(Math.hypot(end.x - c.blob.x, end.y - c.blob.y) < 2, 'the slider at its end shows the goal pose');
  // The pose panel shows the goal's numbers, as the path file has them.
  const goalPose = data.path[data.path.length - 1];
  const poseText = await page.locator('#pose').textContent();
  check([0, 1, 2, 6].every((k) => poseText.includes(goalPose[k].toFixed(5))), `pose panel at the goal: ${poseText.split('\n')[0]}`);
  // Contact points (red, drawn over the parts) at the path poses that have some, and only there.
  await page.evaluate(() => window.cmgViewer.show({ contacts: true }));
  const redPixels = async () => {
    const im = decodePng(await page.locator('#scene canvas').screenshot());
    let n = 0;
    for (let i = 0; i < im.pixels.length; i += 4) if (im.pixels[i] > 200 && im.pixels[i + 1] < 80 && im.pixels[i + 2] < 80) ++n;
    return n;
  };
  const contactsAt = (k) => data.contacts.first[k + 1] - data.contacts.first[k];
  const red = [];
  for (let k = 0; k < poses.length; ++k) { await page.evaluate((v) => window.cmgViewer.setParam(v), k); red.push(await redPixels()); }
  check(contactsAt(1) > 0 && red.every((n, k) => (n > 0) === (contactsAt(k) > 0)),
    `contact points: ${poses.map((_, k) => contactsAt(k)).join(', ')} a pose, red pixels ${red.join(', ')}`);
  await page.evaluate(() => window.cmgViewer.show({ contacts: false }));
  // Play runs the timeline forward (4x), pause stops it.
  await page.evaluate(() => window.cmgViewer.setParam(0));
  await page.selectOption('#speed', '4');
  await page.click('#play');
  await page.waitForFunction(() => Number(document.getElementById('slider').value) > 0, null, { timeout: 20000 });
  await page.click('#play');
  const paused = await page.evaluate(() => [document.getElementById('slider').value, document.getElementById('play').textContent]);
  await page.waitForTimeout(300);
  const later = await page.evaluate(() => document.getElementById('slider').value);
  check(Number(paused[0]) > 0 && later === paused[0] && paused[1] === 'play', `play then pause: slider at ${paused[0]}, then ${later}`);
  // Orbit (drag), zoom (wheel) and pan (shift drag) move the camera; the part's pixels follow it.
  await page.evaluate(() => window.cmgViewer.setParam(0));
  const startWorld = centroidWorld(data.moving_centroid, poses[0]), goalWorld = centroidWorld(data.moving_centroid, poses[poses.length - 1]);
  const projectEnds = () => page.evaluate(([a, b]) => [window.cmgViewer.project(a), window.cmgViewer.project(b)], [startWorld, goalWorld]);
  const drag = async (dx, dy, shift) => {
    if (shift) await page.keyboard.down('Shift');
    await page.mouse.move(300, 300); await page.mouse.down(); await page.mouse.move(300 + dx, 300 + dy, { steps: 4 }); await page.mouse.up();
    if (shift) await page.keyboard.up('Shift');
  };
  const spread = ([a, b]) => Math.hypot(a[0] - b[0], a[1] - b[1]);
  const before = await projectEnds();
  await drag(120, 40, false);
  const orbited = await projectEnds(), orbitBlob = await orangeCentroid(page);
  await page.mouse.move(300, 300); await page.mouse.wheel(0, -400);
  const zoomed = await projectEnds();
  await drag(80, 0, true);
  const panned = await projectEnds();
  const screenMove = (p, q) => Math.hypot(p[0][0] - q[0][0], p[0][1] - q[0][1]);
  check(screenMove(orbited, before) > 20 && Math.hypot(orbitBlob.x - orbited[0][0], orbitBlob.y - orbited[0][1]) < 0.01 * orbitBlob.height,
    `orbit: the start moved ${screenMove(orbited, before).toFixed(1)} px on screen, the part's pixels with it`);
  check(spread(zoomed) / spread(orbited) > 1.3, `zoom: start-goal distance on screen ${spread(orbited).toFixed(1)} -> ${spread(zoomed).toFixed(1)} px`);
  // A sideways pan moves every point sideways only, by 80 px at the orbit's centre (more or less
  // with the point's depth).
  const shifts = [0, 1].map((k) => [panned[k][0] - zoomed[k][0], panned[k][1] - zoomed[k][1]]);
  check(shifts.every(([x, y]) => x > 40 && x < 160 && Math.abs(y) < 1),
    `pan: the start and goal moved ${shifts.map(([x, y]) => `${x.toFixed(1)}, ${y.toFixed(1)}`).join(' and ')} px with the 80 px drag`);
  check(errors.length === 0, `path page: no console error ${errors.join(' | ')}`);
  check(requests.length === 0, `path page: no network request ${requests.join(' ')}`);
  await page.close();
}
{
  const { page, errors, requests } = await open(path.join(work, 'tree.html'));
  await page.evaluate(() => window.cmgViewer.show({ static: false }));
  await page.evaluate(() => window.cmgViewer.setParam(0));
  const first = decodePng(await page.locator('#scene canvas').screenshot());
  const shownFirst = await page.evaluate(() => window.cmgViewer.shownNodes());
  await page.evaluate(() => window.cmgViewer.setParam(39));
  const all = decodePng(await page.locator('#scene canvas').screenshot());
  const shownAll = await page.evaluate(() => window.cmgViewer.shownNodes());
  // Node colours (the blue-teal-green-yellow ramp): green or blue above red.
  const nodePixels = (im) => { let n = 0; for (let i = 0; i < im.pixels.length; i += 4) { const r = im.pixels[i], g = im.pixels[i + 1], b = im.pixels[i + 2]; if ((g > r + 40 || b > r + 60) && g + b > 150) ++n; } return n; };
  check(shownFirst === 1 && shownAll === 40, `tree slider: ${shownFirst} then ${shownAll} of 40 nodes shown`);
  check(nodePixels(all) > nodePixels(first) + 100, `tree: ${nodePixels(first)} then ${nodePixels(all)} node-coloured pixels`);
  check(errors.length === 0, `tree page: no console error ${errors.join(' | ')}`);
  check(requests.length === 0, `tree page: no network request ${requests.join(' ')}`);
  await page.close();
}
await browser.close();
console.log(failures ? `${failures} checks failed` : 'all checks passed');
process.exit(failures ? 1 : 0);
