#!/usr/bin/env node
// Headless-Chromium test of gvio's report.html (docs/report.md).
//
//   node web/test/report_test.mjs --html RUN/report.html --report RUN/report.json
//        [--screenshots DIR] [--max-mb 10] [--kind run|bench] [--runs BENCH/runs.csv]
//        [--chromium /usr/bin/chromium] [--timeout-s 60]
//
// Opens the file:// URL in headless Chromium (playwright-core from web/node_modules, the
// system's Chromium with software WebGL), waits for window.GVIO_READY and checks, one line per
// check (PASS / FAIL):
//   run and bench: no console errors, no page errors, window.GVIO_ERRORS empty; every chart
//     canvas drew its datasets (pixels of the datasets' colours, read in-page with getImageData);
//     the HTML file is under --max-mb MiB
//   run: the 3D canvas (PNG screenshots, decoded here) shows the trajectory colour, and much
//     less of it with the estimate's checkbox cleared, and is not uniform; with a map, the
//     splats were loaded and sorted, and clearing the map's checkbox changes >= 2 % of the view;
//     every number shown with data-gvio-key matches report.json at the displayed precision
//     (and the required keys are there)
//   bench: the runs table has one row of 10 cells per run (and per line of --runs runs.csv);
//     each rendered Markdown table has the cells of its Markdown source
// Exit status: 0 all checks passed, 1 a check failed, 2 usage error, 77 SKIP (no Chromium or
// no playwright-core).
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { createRequire } from 'node:module';
import { pathToFileURL } from 'node:url';

const CHROMIUM_ARGS = [
  '--use-angle=swiftshader', // software WebGL (no GPU in CI / headless)
  '--enable-unsafe-swiftshader', // allow WebGL on SwiftShader (Chromium >= 139 blocks it otherwise)
  '--ignore-gpu-blocklist',
];
const REQUIRED_KEYS = ['frames.processed', 'frames.with_pose', 'peak_memory_mib'];
const MIN_CHART_PIXELS = 400; // non-background pixels of a chart canvas
const MIN_DATA_PIXELS = 20; // pixels in one of the chart's dataset colours
const MIN_TRAJECTORY_PIXELS = 150; // pixels of the trajectory colour in the 3D view
const MIN_3D_COLOURS = 16; // distinct (5-bit quantized) colours in the 3D view
const MIN_SPLAT_FRACTION = 0.02; // of the 3D view's pixels changed by hiding the map

// ------------------------------------------------------------------ arguments and setup

function parseArgs(argv) {
  const args = { maxMb: 10, timeoutS: 60, chromium: process.env.GVIO_CHROMIUM || '/usr/bin/chromium' };
  const names = { '--html': 'html', '--report': 'report', '--screenshots': 'screenshots', '--max-mb': 'maxMb',
    '--kind': 'kind', '--runs': 'runs', '--chromium': 'chromium', '--timeout-s': 'timeoutS' };
  for (let i = 2; i < argv.length; i++) {
    const name = names[argv[i]];
    if (!name || i + 1 >= argv.length) usage('unknown or incomplete argument ' + argv[i]);
    args[name] = argv[++i];
  }
  if (!args.html) usage('--html is required');
  args.maxMb = Number(args.maxMb);
  args.timeoutS = Number(args.timeoutS);
  return args;
}

function usage(message) {
  console.error('report_test: ' + message);
  console.error('usage: node web/test/report_test.mjs --html RUN/report.html --report RUN/report.json ' +
    '[--screenshots DIR] [--max-mb 10] [--kind run|bench] [--runs runs.csv] [--chromium PATH] [--timeout-s 60]');
  process.exit(2);
}

function skip(message) {
  console.log('SKIP: ' + message);
  process.exit(77);
}

/** playwright-core from web/node_modules (beside this script's folder). */
function loadPlaywright() {
  const require = createRequire(new URL('../package.json', import.meta.url));
  try {
    return require('playwright-core');
  } catch {
    return null;
  }
}

function launchOptions(executablePath) {
  const args = [...CHROMIUM_ARGS];
  if (typeof process.getuid === 'function' && process.getuid() === 0) args.push('--no-sandbox');
  return { executablePath, headless: true, args };
}

// ------------------------------------------------------------------ PNG decoding (8-bit RGB / RGBA)

/** Decodes a PNG (8-bit, colour type 2 or 6, not interlaced) to {width, height, rgba}. */
function decodePng(buf) {
  const signature = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
  if (!buf.subarray(0, 8).equals(signature)) throw new Error('not a PNG');
  let header = null;
  const idat = [];
  for (let pos = 8; pos < buf.length;) {
    const length = buf.readUInt32BE(pos);
    const type = buf.toString('latin1', pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + length);
    if (type === 'IHDR') {
      header = { width: data.readUInt32BE(0), height: data.readUInt32BE(4), depth: data[8], colorType: data[9], interlace: data[12] };
    } else if (type === 'IDAT') {
      idat.push(data);
    } else if (type === 'IEND') {
      break;
    }
    pos += 12 + length;
  }
  if (!header) throw new Error('PNG without IHDR');
  const { width, height, depth, colorType, interlace } = header;
  if (depth !== 8 || (colorType !== 2 && colorType !== 6) || interlace !== 0) {
    throw new Error(`unsupported PNG: depth ${depth}, colour type ${colorType}, interlace ${interlace}`);
  }
  const bpp = colorType === 6 ? 4 : 3;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * bpp;
  const rgba = Buffer.alloc(width * height * 4);
  let prev = Buffer.alloc(stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const cur = unfilter(filter, line, prev, bpp);
    for (let x = 0; x < width; x++) {
      const o = (y * width + x) * 4;
      rgba[o] = cur[x * bpp];
      rgba[o + 1] = cur[x * bpp + 1];
      rgba[o + 2] = cur[x * bpp + 2];
      rgba[o + 3] = bpp === 4 ? cur[x * bpp + 3] : 255;
    }
    prev = cur;
  }
  return { width, height, rgba };
}

function unfilter(filter, line, prev, bpp) {
  const cur = Buffer.alloc(line.length);
  for (let i = 0; i < line.length; i++) {
    const left = i >= bpp ? cur[i - bpp] : 0;
    const up = prev[i];
    const upLeft = i >= bpp ? prev[i - bpp] : 0;
    let predictor;
    switch (filter) {
      case 0: predictor = 0; break;
      case 1: predictor = left; break;
      case 2: predictor = up; break;
      case 3: predictor = (left + up) >> 1; break;
      case 4: predictor = paeth(left, up, upLeft); break;
      default: throw new Error('bad PNG filter ' + filter);
    }
    cur[i] = (line[i] + predictor) & 0xff;
  }
  return cur;
}

function paeth(a, b, c) {
  const p = a + b - c;
  const pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

/** The most frequent colour of a decoded image (the background of a sparse view). */
function dominantColour(img) {
  const counts = new Map();
  for (let i = 0; i < img.rgba.length; i += 4) {
    const key = (img.rgba[i] << 16) | (img.rgba[i + 1] << 8) | img.rgba[i + 2];
    counts.set(key, (counts.get(key) || 0) + 1);
  }
  let best = 0, bestCount = -1;
  for (const [key, n] of counts) if (n > bestCount) { best = key; bestCount = n; }
  return [best >> 16, (best >> 8) & 255, best & 255];
}

/** Pixels farther than `tolerance` (sum of channel differences) from `colour`. */
function pixelsAway(img, colour, tolerance = 30) {
  let n = 0;
  for (let i = 0; i < img.rgba.length; i += 4) {
    const d = Math.abs(img.rgba[i] - colour[0]) + Math.abs(img.rgba[i + 1] - colour[1]) + Math.abs(img.rgba[i + 2] - colour[2]);
    if (d > tolerance) n++;
  }
  return n;
}

function hexColour(hex) {
  const m = /^#?([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i.exec(hex || '');
  return m ? [1, 2, 3].map((i) => parseInt(m[i], 16)) : null;
}

/** Pixels near `colour` and the number of distinct 5-bit colours of a decoded image. */
function imageStats(img, colour) {
  let near = 0;
  const distinct = new Set();
  for (let i = 0; i < img.rgba.length; i += 4) {
    const [r, g, b] = [img.rgba[i], img.rgba[i + 1], img.rgba[i + 2]];
    if (Math.abs(r - colour[0]) <= 40 && Math.abs(g - colour[1]) <= 50 && Math.abs(b - colour[2]) <= 60) near++;
    distinct.add(((r >> 3) << 10) | ((g >> 3) << 5) | (b >> 3));
  }
  return { near, distinct: distinct.size };
}

// ------------------------------------------------------------------ checks

const results = [];

function check(name, ok, detail) {
  results.push({ name, ok });
  console.log(`${ok ? 'PASS' : 'FAIL'} ${name}${detail ? ': ' + detail : ''}`);
}

/**
 * The value at a dotted path; a key that itself contains dots (timing_ms's "pipeline.frame")
 * matches whole, the longest key first.
 */
function get(obj, dotted) {
  if (obj === null || typeof obj !== 'object') return undefined;
  if (Object.prototype.hasOwnProperty.call(obj, dotted)) return obj[dotted];
  const parts = dotted.split('.');
  for (let i = parts.length - 1; i >= 1; i--) {
    const head = parts.slice(0, i).join('.');
    if (!Object.prototype.hasOwnProperty.call(obj, head)) continue;
    const value = get(obj[head], parts.slice(i).join('.'));
    if (value !== undefined) return value;
  }
  return undefined;
}

/** Does the displayed text match `value` (report.json) at the displayed precision? */
function matchesDisplayed(text, value, scale) {
  const shown = text.trim();
  if (shown === 'yes' || shown === 'no') {
    const flag = typeof value === 'boolean' || value === 0 || value === 1;
    return flag && shown === (value ? 'yes' : 'no');
  }
  if (typeof value === 'string') return shown === value;
  if (typeof value !== 'number') return false;
  const m = /^[-+]?\d+(?:\.(\d+))?(?:e[-+]?\d+)?/i.exec(shown);
  if (!m) return false;
  const decimals = m[1] ? m[1].length : 0;
  const expected = value * scale;
  return Math.abs(Number(m[0]) - expected) <= 0.5 * 10 ** -decimals + 1e-9 * Math.abs(expected);
}

function checkNumbers(shown, report) {
  const bad = [];
  for (const s of shown) {
    const value = get(report, s.key);
    if (!matchesDisplayed(s.text, value, s.scale)) {
      bad.push(`${s.key}: shown "${s.text.trim()}", report.json ${JSON.stringify(value)}`);
    }
  }
  check('shown numbers match report.json', shown.length > 0 && !bad.length,
    bad.length ? bad.join('; ') : `${shown.length} values`);
  const required = [...REQUIRED_KEYS, ...(report.eval ? ['eval.ate_rmse_m'] : [])];
  const keys = new Set(shown.map((s) => s.key));
  const missing = required.filter((k) => !keys.has(k));
  check('required summary keys shown', !missing.length, missing.length ? 'missing ' + missing.join(', ') : required.join(', '));
}

/** In-page: per chart, non-background pixels and pixels in the datasets' colours. */
function chartPixels() {
  const scratch = document.createElement('canvas').getContext('2d');
  const rgb = (css) => {
    scratch.fillStyle = '#000';
    scratch.fillStyle = css;
    const v = scratch.fillStyle;
    if (v.startsWith('#')) return [1, 3, 5].map((i) => parseInt(v.slice(i, i + 2), 16));
    const m = /rgba?\(([^)]+)\)/.exec(v);
    return m ? m[1].split(',').slice(0, 3).map(Number) : null;
  };
  return (window.GVIO_CHARTS || []).map((chart) => {
    const colours = [];
    for (const ds of chart.data.datasets) {
      for (const c of [ds.borderColor, ds.backgroundColor].flat()) if (typeof c === 'string') colours.push(rgb(c));
    }
    const { width, height } = chart.canvas;
    const px = chart.canvas.getContext('2d').getImageData(0, 0, width, height).data;
    const bg = [px[0], px[1], px[2], px[3]];
    let nonBackground = 0, dataPixels = 0;
    for (let i = 0; i < px.length; i += 4) {
      if (px[i] !== bg[0] || px[i + 1] !== bg[1] || px[i + 2] !== bg[2] || px[i + 3] !== bg[3]) nonBackground++;
      if (px[i + 3] < 64) continue;
      const near = (c) => c && Math.abs(px[i] - c[0]) + Math.abs(px[i + 1] - c[1]) + Math.abs(px[i + 2] - c[2]) < 40;
      if (colours.some(near)) dataPixels++;
    }
    return { title: chart.canvas.getAttribute('aria-label') || chart.config.type, width, height, nonBackground, dataPixels };
  });
}

async function checkCharts(page) {
  const charts = await page.evaluate(chartPixels);
  check('charts exist', charts.length > 0, `${charts.length} charts`);
  for (const c of charts) {
    check(`chart "${c.title}" drawn`, c.nonBackground >= MIN_CHART_PIXELS && c.dataPixels >= MIN_DATA_PIXELS,
      `${c.width}x${c.height}, ${c.nonBackground} non-background pixels, ${c.dataPixels} in dataset colours`);
  }
}

async function checkView3d(page, pageData, args) {
  const handle = await page.evaluateHandle(() => window.GVIO_VIEW3D);
  const canvas = handle.asElement();
  if (!canvas) {
    check('3D view canvas', false, 'window.GVIO_VIEW3D is not an element');
    return;
  }
  const colourHex = await canvas.getAttribute('data-gvio-trajectory-color');
  const colour = hexColour(colourHex) || [255, 136, 0];
  const png = await canvas.screenshot({ type: 'png' });
  if (args.screenshots) fs.writeFileSync(path.join(args.screenshots, 'report_3d.png'), png);
  const img = decodePng(png);
  const s = imageStats(img, colour);
  // the same view with the estimate hidden: the trajectory colour must come from the trajectory
  const hidden = await screenshotWithout(page, canvas, 'estimate');
  const without = hidden ? imageStats(decodePng(hidden), colour).near : 0;
  check('3D view shows the trajectory', s.near - without >= MIN_TRAJECTORY_PIXELS,
    `${s.near} pixels near ${colourHex || '#ff8800'} in ${img.width}x${img.height}, ` +
    (hidden ? `${without} with the estimate hidden` : 'no estimate checkbox to compare'));
  check('3D view is not uniform', s.distinct >= MIN_3D_COLOURS, `${s.distinct} distinct colours`);
  const stats = await page.evaluate(() => window.GVIO_VIEW3D_STATS || null);
  if (pageData.hasMap) {
    const sp = stats && stats.splats;
    check('3D view loaded and sorted the Gaussian splats', !!(sp && sp.rendered && sp.count > 0),
      sp ? `${sp.count} splats loaded (map.count ${pageData.mapCount}), ${sp.sorted} sorted in view` +
        (sp.error ? ', error: ' + sp.error : '') : 'no GVIO_VIEW3D_STATS');
    // the same view with the map hidden: the splats must have covered part of the view
    const noMap = await screenshotWithout(page, canvas, 'map');
    const off = noMap ? decodePng(noMap) : null;
    const bg = off ? dominantColour(off) : null;
    const covered = off ? pixelsAway(img, bg) - pixelsAway(off, bg) : 0;
    check('3D view shows the Gaussian splats', covered >= MIN_SPLAT_FRACTION * img.width * img.height,
      off ? `${(100 * covered / (img.width * img.height)).toFixed(1)} % of the view covered by splats` : 'no map checkbox to compare');
  }
}

/** A screenshot of the 3D canvas with the layer `name` unchecked (restored after); null without its checkbox. */
async function screenshotWithout(page, canvas, name) {
  const box = page.locator(`input[data-gvio-toggle="${name}"]`);
  if (!(await box.count())) return null;
  const frames = () => page.evaluate(() => new Promise((resolve) =>
    requestAnimationFrame(() => requestAnimationFrame(() => requestAnimationFrame(resolve)))));
  await box.uncheck();
  await frames();
  const png = await canvas.screenshot({ type: 'png' });
  await box.check();
  await frames();
  return png;
}

/** Cells (header included) of every Markdown table in `md`. */
function markdownCellCounts(md) {
  const counts = [];
  let inTable = false;
  for (const line of String(md).split('\n')) {
    if (!/^\s*\|/.test(line)) { inTable = false; continue; }
    if (/^\s*\|?\s*:?-{2,}/.test(line)) continue;
    const cells = line.trim().replace(/^\|/, '').replace(/\|$/, '').split('|').length;
    if (!inTable) { counts.push(0); inTable = true; }
    counts[counts.length - 1] += cells;
  }
  return counts;
}

async function checkBenchTables(page, args) {
  const t = await page.evaluate(() => {
    const data = JSON.parse(document.getElementById('gvio-data').textContent);
    const runsTable = document.getElementById('gvio-runs-table');
    const rows = runsTable ? [...runsTable.querySelectorAll('tbody tr')].map((r) => r.cells.length) : null;
    const md = {};
    for (const table of document.querySelectorAll('table[data-gvio-md]')) {
      const src = table.getAttribute('data-gvio-md');
      (md[src] = md[src] || []).push(table.querySelectorAll('th, td').length);
    }
    return { runs: (data.bench && data.bench.runs || []).length, rows, md,
      sources: { table_md: data.bench && data.bench.table_md, timing_md: data.bench && data.bench.timing_md } };
  });
  check('runs table: a row per run', !!t.rows && t.rows.length === t.runs && t.runs > 0,
    t.rows ? `${t.rows.length} rows, ${t.runs} runs in the data` : 'no #gvio-runs-table');
  check('runs table: 10 cells a row', !!t.rows && t.rows.every((n) => n === 10),
    t.rows ? `${t.rows.reduce((a, b) => a + b, 0)} cells` : '');
  if (args.runs) {
    const lines = fs.readFileSync(args.runs, 'utf8').trim().split('\n').length - 1;
    check('runs table matches runs.csv', !!t.rows && t.rows.length === lines, `${lines} runs in ${args.runs}`);
  }
  for (const [src, md] of Object.entries(t.sources)) {
    if (!md) continue;
    const want = markdownCellCounts(md);
    const got = t.md[src] || [];
    check(`${src} rendered as tables`, JSON.stringify(want) === JSON.stringify(got),
      `cells per table ${JSON.stringify(got)}, Markdown ${JSON.stringify(want)}`);
  }
}

// ------------------------------------------------------------------ main

async function main() {
  const args = parseArgs(process.argv);
  const playwright = loadPlaywright();
  if (!playwright) skip('playwright-core is not installed in web/node_modules (npm ci in web/)');
  if (!fs.existsSync(args.chromium)) skip(`no Chromium at ${args.chromium} (apt-get install chromium, or --chromium PATH)`);
  if (!fs.existsSync(args.html)) usage('no such file ' + args.html);
  if (args.screenshots) fs.mkdirSync(args.screenshots, { recursive: true });

  const browser = await playwright.chromium.launch(launchOptions(args.chromium));
  try {
    const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
    const consoleErrors = [], pageErrors = [];
    page.on('console', (msg) => { if (msg.type() === 'error') consoleErrors.push(msg.text()); });
    page.on('pageerror', (err) => pageErrors.push(String(err && err.message ? err.message : err)));

    await page.goto(pathToFileURL(path.resolve(args.html)).href, { waitUntil: 'load' });
    let ready = true;
    try {
      await page.waitForFunction(() => window.GVIO_READY === true, null, { timeout: args.timeoutS * 1000 });
    } catch {
      ready = false;
    }
    const info = await page.evaluate(() => {
      let data = null;
      try { data = JSON.parse(document.getElementById('gvio-data').textContent); } catch { /* reported below */ }
      return { errors: window.GVIO_ERRORS || null, readyMs: window.GVIO_READY_MS || null,
        kind: data && data.kind, hasMap: !!(data && data.map && data.map.base64), mapCount: data && data.map && data.map.count };
    });
    const kind = args.kind || info.kind || 'run';
    check('page ready (window.GVIO_READY)', ready,
      ready ? `after ${Math.round(info.readyMs)} ms, kind ${kind}` : `not within ${args.timeoutS} s`);
    check('no console errors', !consoleErrors.length, consoleErrors.slice(0, 5).join(' | '));
    check('no page errors', !pageErrors.length, pageErrors.slice(0, 5).join(' | '));
    check('GVIO_ERRORS empty', Array.isArray(info.errors) && !info.errors.length,
      Array.isArray(info.errors) ? info.errors.slice(0, 5).join(' | ') : 'window.GVIO_ERRORS missing');

    const sizeMb = fs.statSync(args.html).size / 1048576;
    check('HTML size', sizeMb < args.maxMb, `${sizeMb.toFixed(2)} MiB (limit ${args.maxMb} MiB)`);

    if (ready) {
      await checkCharts(page);
      if (kind === 'bench') {
        await checkBenchTables(page, args);
      } else {
        await checkView3d(page, info, args);
        if (!args.report) usage('--report is required for a run report');
        const report = JSON.parse(fs.readFileSync(args.report, 'utf8'));
        const shown = await page.$$eval('[data-gvio-key]', (els) => els.map((e) => ({ key: e.getAttribute('data-gvio-key'),
          text: e.textContent, scale: Number(e.getAttribute('data-gvio-scale') || 1) })));
        checkNumbers(shown, report);
      }
    }
    if (args.screenshots) {
      await page.evaluate(() => window.scrollTo(0, 0));
      await page.screenshot({ path: path.join(args.screenshots, 'report_page.png'), fullPage: true });
      console.log(`screenshots in ${args.screenshots}`);
    }
  } finally {
    await browser.close();
  }
  const failed = results.filter((r) => !r.ok).length;
  console.log(failed ? `${failed} of ${results.length} checks FAILED` : `all ${results.length} checks passed`);
  process.exit(failed ? 1 : 0);
}

main().catch((err) => {
  console.error('report_test: ' + (err && err.stack ? err.stack : err));
  process.exit(1);
});
