// A screenshot of a `cmg view` page in headless Chromium, at a chosen path parameter (the
// README's picture: docs/images/viewer.png, docs/viewer.md).
// Usage: node viewer/test/screenshot.mjs PAGE.html OUT.png [PARAM=0] [WIDTH=1100] [HEIGHT=720]
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const [page, out, param = '0', width = '1100', height = '720'] = process.argv.slice(2);
if (!page || !out) { console.error('usage: node screenshot.mjs PAGE.html OUT.png [PARAM] [WIDTH] [HEIGHT]'); process.exit(2); }
const viewer = path.join(path.dirname(fileURLToPath(import.meta.url)), '..');
const { chromium } = createRequire(path.join(viewer, 'package.json'))('playwright-core');
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
const tab = await browser.newPage({ viewport: { width: Number(width), height: Number(height) } });
const errors = [];
tab.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
tab.on('pageerror', (e) => errors.push(String(e)));
await tab.goto('file://' + path.resolve(page), { timeout: 180000 });
await tab.waitForFunction(() => window.cmgViewer && window.cmgViewer.ready, null, { timeout: 180000 });
await tab.evaluate((s) => window.cmgViewer.setParam(s), Number(param));
await tab.screenshot({ path: out });
await browser.close();
if (errors.length) { console.error(`${page}: ${errors.join(' | ')}`); process.exit(1); }
console.log(`${out}: ${page} at path parameter ${param}, ${width}x${height}`);
