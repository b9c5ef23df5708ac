#!/usr/bin/env node
// Load-time benchmark of gvio's report.html (not a test): opens the file N times in headless
// Chromium (a fresh page each time, one browser) and prints the median time from navigation
// start to window.GVIO_READY (every chart drawn and the 3D view's first complete frame), the
// median of each stage the page records (window.GVIO_TIMING), and the file size.
//
//   node bench/report_load.mjs RUN/report.html [--runs 5] [--chromium /usr/bin/chromium]
//
// playwright-core comes from web/node_modules; Chromium from /usr/bin/chromium (or $GVIO_CHROMIUM),
// with software WebGL (SwiftShader), so the 3D part of the time is a CPU-rendering figure.
// Exit status 77 ("SKIP: ...") without Chromium or playwright-core.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { pathToFileURL } from 'node:url';

const CHROMIUM_ARGS = ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'];
const READY_TIMEOUT_MS = 120000;

function parseArgs(argv) {
  const args = { runs: 5, chromium: process.env.GVIO_CHROMIUM || '/usr/bin/chromium', html: null };
  for (let i = 2; i < argv.length; i++) {
    if (argv[i] === '--runs') args.runs = Number(argv[++i]);
    else if (argv[i] === '--chromium') args.chromium = argv[++i];
    else if (!args.html) args.html = argv[i];
    else usage('unexpected argument ' + argv[i]);
  }
  if (!args.html || !(args.runs >= 1)) usage('a report.html and --runs >= 1 are needed');
  return args;
}

function usage(message) {
  console.error('report_load: ' + message + '\nusage: node bench/report_load.mjs RUN/report.html [--runs N] [--chromium PATH]');
  process.exit(2);
}

function loadPlaywright() {
  const require = createRequire(new URL('../web/package.json', import.meta.url));
  try {
    return require('playwright-core');
  } catch {
    return null;
  }
}

function median(values) {
  const v = [...values].sort((a, b) => a - b);
  return v.length % 2 ? v[(v.length - 1) / 2] : (v[v.length / 2 - 1] + v[v.length / 2]) / 2;
}

/** One load: ms from navigation start to GVIO_READY, with the page's stage times. */
async function loadOnce(browser, url) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  try {
    await page.goto(url, { waitUntil: 'commit' });
    await page.waitForFunction(() => window.GVIO_READY === true, null, { timeout: READY_TIMEOUT_MS });
    return await page.evaluate(() => ({ ready: window.GVIO_READY_MS, errors: (window.GVIO_ERRORS || []).length,
      ...(window.GVIO_TIMING || {}), ...(window.GVIO_VIEW3D_STATS ? { lines_ms: window.GVIO_VIEW3D_STATS.lines_ms } : {}) }));
  } finally {
    await page.close();
  }
}

async function main() {
  const args = parseArgs(process.argv);
  const playwright = loadPlaywright();
  if (!playwright) { console.log('SKIP: playwright-core is not installed in web/node_modules'); process.exit(77); }
  if (!fs.existsSync(args.chromium)) { console.log('SKIP: no Chromium at ' + args.chromium); process.exit(77); }
  const file = path.resolve(args.html);
  const size = fs.statSync(file).size;
  const chromeArgs = [...CHROMIUM_ARGS];
  if (typeof process.getuid === 'function' && process.getuid() === 0) chromeArgs.push('--no-sandbox');
  const browser = await playwright.chromium.launch({ executablePath: args.chromium, headless: true, args: chromeArgs });
  const loads = [];
  try {
    for (let i = 0; i < args.runs; i++) {
      const r = await loadOnce(browser, pathToFileURL(file).href);
      loads.push(r);
      console.log(`load ${i + 1}/${args.runs}: ready after ${Math.round(r.ready)} ms` + (r.errors ? ` (${r.errors} page errors)` : ''));
    }
  } finally {
    await browser.close();
  }
  const stages = ['data_ms', 'charts_ms', 'modules_ms', 'lines_ms', 'view3d_ms']
    .filter((k) => loads.every((l) => Number.isFinite(l[k])))
    .map((k) => `${k.replace('_ms', '')} ${Math.round(median(loads.map((l) => l[k])))}`);
  console.log(`file: ${file}`);
  console.log(`size: ${(size / 1048576).toFixed(2)} MiB (${size} bytes)`);
  console.log(`median time to GVIO_READY: ${Math.round(median(loads.map((l) => l.ready)))} ms over ${loads.length} loads` +
    ` (min ${Math.round(Math.min(...loads.map((l) => l.ready)))}, max ${Math.round(Math.max(...loads.map((l) => l.ready)))})`);
  if (stages.length) console.log(`median stage ends [ms since navigation start]: ${stages.join(', ')}`);
}

main().catch((err) => {
  console.error('report_load: ' + (err && err.stack ? err.stack : err));
  process.exit(1);
});
