// Load time of a `cmg view` page in headless Chromium, a fresh page each run: from navigation
// start to the first drawn frame (the page's timings.first_frame, taken after a pixel read that
// waits for the GPU's work), and the wall time from page.goto until the page is ready (the plot
// drawn too). Prints the size, the load average and the times (docs/viewer.md).
// Usage: node bench/viewer_load.mjs PAGE.html [RUNS=5]
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const [file, runs = '5'] = process.argv.slice(2);
if (!file) { console.error('usage: node bench/viewer_load.mjs PAGE.html [RUNS]'); process.exit(2); }
const viewer = path.join(path.dirname(fileURLToPath(import.meta.url)), '..', 'viewer');
const { chromium } = createRequire(path.join(viewer, 'package.json'))('playwright-core');
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
const url = 'file://' + path.resolve(file), frames = [], walls = [];
const load = () => os.loadavg().map((v) => v.toFixed(2)).join(' ');
const loadBefore = load();
const s = (ms) => (ms / 1e3).toFixed(2);
for (let i = 0; i < Number(runs); ++i) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  const t0 = performance.now();
  await page.goto(url);
  await page.waitForFunction(() => window.cmgViewer && window.cmgViewer.ready, null, { polling: 10, timeout: 60000 })
    .catch((e) => { console.error(`run ${i + 1}: ${errors.join(' | ') || e.message}`); process.exit(1); });
  walls.push((performance.now() - t0) / 1000);
  const t = await page.evaluate(() => window.cmgViewer.timings);
  frames.push(t.first_frame / 1000);
  console.log(`run ${i + 1}: first frame ${s(t.first_frame)} s (script starts ${s(t.module_start)} s, data parsed ` +
    `${s(t.data_parsed)} s), plot drawn ${s(t.plot_drawn)} s; goto to ready ${walls[i].toFixed(2)} s`);
  await page.close();
}
await browser.close();
const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)].toFixed(2);
console.log(`${file}: ${(fs.statSync(file).size / 1e6).toFixed(2)} MB; first frame ` +
  `${[...frames].sort((a, b) => a - b).map((t) => t.toFixed(2)).join(' ')} s (median ${median(frames)} s), ` +
  `goto to ready median ${median(walls)} s, ${frames.length} runs; load average ${loadBefore} before, ${load()} after`);
