// Load time of a `cmg view` page in headless Chromium: from navigation to the first drawn frame
// (window.cmgViewer.ready), fresh page each run; prints the size and the times (docs/viewer.md).
// Usage: node bench/viewer_load.mjs PAGE.html [RUNS=5]
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const [file, runs = '5'] = process.argv.slice(2);
if (!file) { console.error('usage: node bench/viewer_load.mjs PAGE.html [RUNS]'); process.exit(2); }
const viewer = path.join(path.dirname(fileURLToPath(import.meta.url)), '..', 'viewer');
const { chromium } = createRequire(path.join(viewer, 'package.json'))('playwright-core');
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
const url = 'file://' + path.resolve(file), times = [];
for (let i = 0; i < Number(runs); ++i) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const t0 = performance.now();
  await page.goto(url);
  await page.waitForFunction(() => window.cmgViewer && window.cmgViewer.ready, null, { polling: 10, timeout: 60000 });
  times.push((performance.now() - t0) / 1000);
  const t = await page.evaluate(() => window.cmgViewer.timings);
  console.log(`run ${i + 1}: ${times[i].toFixed(2)} s; in the page: script starts ${(t.module_start / 1e3).toFixed(2)} s, ` +
    `data parsed ${(t.data_parsed / 1e3).toFixed(2)} s, first frame ${(t.first_frame / 1e3).toFixed(2)} s`);
  await page.close();
}
await browser.close();
times.sort((a, b) => a - b);
console.log(`${file}: ${(fs.statSync(file).size / 1e6).toFixed(2)} MB, load ${times.map((t) => t.toFixed(2)).join(' ')} s ` +
  `(median ${times[Math.floor(times.length / 2)].toFixed(2)} s, ${times.length} runs)`);
