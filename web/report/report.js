/* gvio report.html: the page script (a classic script, inlined by gvio/report/html_report.cpp).
 *
 * Reads the data object of <script id="gvio-data"> (docs/report.md), draws the summary, the
 * tables and the Chart.js plots, then loads the 3D view: the ES modules inlined as text
 * (three.js, OrbitControls, gaussian-splats-3d, view3d.js) become Blob URLs behind an import map,
 * because a page opened from file:// cannot load modules by URL.
 *
 * State for web/test/report_test.mjs and bench/report_load.mjs:
 *   window.GVIO_READY     true once every chart is drawn and the 3D view has rendered a frame
 *                         (or failed and said so); window.GVIO_READY_MS: performance.now() then
 *   window.GVIO_ERRORS    every caught error (also shown on the page)
 *   window.GVIO_CHARTS    the Chart instances
 *   window.GVIO_VIEW3D    the 3D view's canvas (null without one)
 *   window.GVIO_TIMING    ms since navigation start at each stage (data_ms, charts_ms, modules_ms, view3d_ms)
 *
 * Summary numbers: each shown value of report.json sits in an element with
 * data-gvio-key="<dotted path into report.json>" (a key containing dots, like timing_ms's
 * "pipeline.frame", is written as is: timing_ms.pipeline.frame.mean_ms) whose text starts with
 * value * data-gvio-scale (default 1) with a fixed number of decimals, then the unit:
 *   ATE / distances   metres, 4 decimals      "0.0043 m"
 *   rotation error    degrees, 3 decimals     "0.314 deg"
 *   time offsets      ms (scale 1000), 3 dec. "1.394 ms"
 *   ratios            percent (scale 100), 1  "93.8 %"
 *   durations         s, 2 decimals           "15.65 s";  fps 2 decimals; memory MiB, 1 decimal
 *   counts            integers                "151"
 *   booleans          "yes" / "no";  strings verbatim (health.status, initialization.method)
 * A missing (null) value is shown as "n/a" without data-gvio-key.
 */
(function () {
  'use strict';

  window.GVIO_READY = false;
  window.GVIO_ERRORS = [];
  window.GVIO_CHARTS = [];
  window.GVIO_VIEW3D = null;
  window.GVIO_TIMING = {}; // performance.now() at each stage (ms since navigation start)
  const stage = (name) => { window.GVIO_TIMING[name] = Math.round(performance.now()); };

  const COLOR = {
    estimate: '#f28c28',
    truth: '#6b7280',
    truthWide: 'rgba(107, 114, 128, 0.45)',
    start: '#2f9e44',
    trans: '#d9480f',
    rot: '#7048e8',
    frontend: '#1c7ed6',
    backend: '#e8590c',
    init: '#2f9e44',
    restart: '#e03131',
    noPose: 'rgba(224, 49, 49, 0.08)',
    series: ['#1c7ed6', '#f28c28', '#2f9e44', '#7048e8', '#e03131', '#0c8599', '#c2255c', '#5c940d',
      '#862e9c', '#e8590c'],
  };

  // ------------------------------------------------------------------ errors

  let errorBox = null;

  function recordError(where, err) {
    const message = err && err.message ? err.message : String(err);
    const text = where + ': ' + message;
    window.GVIO_ERRORS.push(text);
    console.error('gvio report: ' + text, err && err.stack ? err.stack : '');
    showErrors();
  }

  function showErrors() {
    if (!errorBox || !window.GVIO_ERRORS.length) return;
    errorBox.hidden = false;
    errorBox.textContent = 'Errors while drawing this report:\n' + window.GVIO_ERRORS.join('\n');
  }

  /** Runs one part of the page; an exception is recorded and the rest of the page goes on. */
  function guarded(where, fn) {
    try {
      return fn();
    } catch (err) {
      recordError(where, err);
      return null;
    }
  }

  window.addEventListener('error', (e) => recordError('uncaught', e.error || e.message));
  window.addEventListener('unhandledrejection', (e) => recordError('unhandled promise', e.reason));

  // ------------------------------------------------------------------ DOM helpers

  /** el('div', {class: 'x'}, child, 'text', ...): a new element. */
  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    for (const [name, value] of Object.entries(attrs || {})) {
      if (value === null || value === undefined || value === false) continue;
      if (name === 'text') node.textContent = value;
      else if (name.startsWith('on')) node.addEventListener(name.slice(2), value);
      else node.setAttribute(name, value === true ? '' : value);
    }
    for (const child of children.flat(Infinity)) {
      if (child === null || child === undefined || child === false) continue;
      node.append(child instanceof Node ? child : document.createTextNode(String(child)));
    }
    return node;
  }

  function section(parent, title, ...children) {
    const node = el('section', { class: 'gvio-section' }, el('h2', { text: title }), ...children);
    parent.append(node);
    return node;
  }

  function emptyNote(text) { return el('div', { class: 'gvio-empty', text }); }

  // ------------------------------------------------------------------ data helpers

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

  function isNum(v) { return typeof v === 'number' && Number.isFinite(v); }

  /**
   * A table of equal-length arrays: accepts {a: [...], b: [...]} (columns) or [{a, b}, ...]
   * (rows, turned into columns). Returns the columns, or null when `key` has no data.
   */
  function columns(value, key) {
    if (!value || typeof value !== 'object') return null;
    if (Array.isArray(value)) {
      if (!value.length || !value[0] || typeof value[0] !== 'object') return null;
      const out = {};
      for (const name of Object.keys(value[0])) out[name] = value.map((row) => (row ? row[name] : null));
      value = out;
    }
    return Array.isArray(value[key]) && value[key].length ? value : null;
  }

  /** [{x, y, t}] from two named columns (non-finite entries dropped). */
  function points(cols, xName, yName, tName) {
    const xs = cols[xName] || [], ys = cols[yName] || [], ts = tName ? cols[tName] || [] : [];
    const out = [];
    for (let i = 0; i < Math.min(xs.length, ys.length); i++) {
      if (isNum(xs[i]) && isNum(ys[i])) out.push({ x: xs[i], y: ys[i], t: ts[i] });
    }
    return out;
  }

  /** Time series of one column against t (frames: t, or the frame index without t). */
  function series(cols, name) {
    const ts = cols.t || (cols[name] || []).map((_, i) => i);
    return points({ t: ts, v: cols[name] || [] }, 't', 'v');
  }

  function fixed(v, digits) { return isNum(v) ? v.toFixed(digits) : 'n/a'; }

  /** A tooltip number: integers as they are, others with 4 significant digits. */
  function shortNumber(v) {
    if (!isNum(v)) return 'n/a';
    if (Number.isInteger(v)) return String(v);
    return Math.abs(v) >= 1000 ? v.toFixed(1) : v.toPrecision(4);
  }

  // ------------------------------------------------------------------ summary statistics

  /**
   * One row of a summary card: `spec` = {label, key, digits, unit, scale, kind} where kind is
   * 'num' (default), 'bool' or 'text'; see the formats at the top of this file.
   */
  function statRow(report, spec) {
    const value = get(report, spec.key);
    const dt = el('dt', { text: spec.label });
    if (value === null || value === undefined || (typeof value === 'number' && !Number.isFinite(value))) {
      return [dt, el('dd', { class: 'gvio-missing', text: spec.missing || 'n/a' })];
    }
    const scale = spec.scale || 1;
    let text;
    if (spec.kind === 'bool') text = value ? 'yes' : 'no';
    else if (spec.kind === 'text' || typeof value !== 'number') text = String(value);
    else text = (value * scale).toFixed(spec.digits || 0) + (spec.unit ? ' ' + spec.unit : '');
    const attrs = { 'data-gvio-key': spec.key, text, title: spec.key };
    if (scale !== 1) attrs['data-gvio-scale'] = String(scale);
    return [dt, el('dd', attrs)];
  }

  function statCard(report, title, specs, extra) {
    return el('div', { class: 'gvio-card' }, el('h3', { text: title }),
      el('dl', { class: 'gvio-stat-list' }, specs.map((s) => statRow(report, s))), extra);
  }

  function listNote(title, items) {
    if (!Array.isArray(items) || !items.length) return null;
    return el('div', { class: 'gvio-note' }, title, el('ul', {}, items.map((s) => el('li', { text: String(s) }))));
  }

  const M = { digits: 4, unit: 'm' };
  const MS = { digits: 3, unit: 'ms', scale: 1000 };

  function renderSummary(app, report) {
    const cards = el('div', { class: 'gvio-stats' });
    cards.append(statCard(report, 'Run', [
      { label: 'dataset', key: 'dataset', kind: 'text' },
      { label: 'frames processed', key: 'frames.processed' },
      { label: 'frames total', key: 'frames.total' },
      { label: 'frames with a pose', key: 'frames.with_pose' },
      { label: 'pose ratio', key: 'frames.pose_ratio', digits: 1, unit: '%', scale: 100 },
      { label: 'frames lost', key: 'frames.lost' },
      { label: 'success', key: 'success', kind: 'bool' },
      { label: 'partial run', key: 'partial', kind: 'bool' },
      { label: 'segments', key: 'segments' },
    ], [listNote('failure reasons:', report.failure_reasons), listNote('dataset warnings:', report.dataset_warnings)]));

    const noGt = report.eval ? 'n/a' : 'no ground truth';
    cards.append(statCard(report, 'Accuracy (vs ground truth)', [
      { label: 'ATE RMSE', key: 'eval.ate_rmse_m', ...M, missing: noGt },
      { label: 'ATE mean', key: 'eval.ate_mean_m', ...M, missing: noGt },
      { label: 'ATE max', key: 'eval.ate_max_m', ...M, missing: noGt },
      { label: 'rotation RMSE', key: 'eval.ate_rot_rmse_deg', digits: 3, unit: 'deg', missing: noGt },
      { label: 'matched poses', key: 'eval.matched', missing: noGt },
      { label: 'alignment', key: 'eval.align', kind: 'text', missing: noGt },
      { label: 'path length', key: 'health.ground_truth.path_length_m', digits: 2, unit: 'm', missing: noGt },
    ]));

    cards.append(statCard(report, 'Initialization and health', [
      { label: 'health', key: 'health.status', kind: 'text' },
      { label: 'init method', key: 'initialization.method', kind: 'text' },
      { label: 'init time', key: 'initialization.time_s', digits: 2, unit: 's' },
      { label: 'restarts', key: 'health.restarts' },
      { label: 'diverged restarts', key: 'health.diverged_restarts' },
      { label: 'continued restarts', key: 'continued_restarts' },
      { label: 'max speed', key: 'health.max_speed_mps', digits: 2, unit: 'm/s' },
      { label: 'non-finite poses', key: 'health.nonfinite_poses' },
      { label: 'outliers dropped', key: 'health.outliers_dropped' },
    ]));

    cards.append(statCard(report, 'Performance', [
      { label: 'wall time', key: 'wall_s', digits: 2, unit: 's' },
      { label: 'frames per second', key: 'fps', digits: 2, unit: 'fps' },
      { label: 'peak memory', key: 'peak_memory_mib', digits: 1, unit: 'MiB' },
      { label: 'frame (mean)', key: 'timing_ms.pipeline.frame.mean_ms', digits: 2, unit: 'ms' },
      { label: 'front-end (mean)', key: 'timing_ms.frontend.total.mean_ms', digits: 2, unit: 'ms' },
      { label: 'optimization (mean)', key: 'timing_ms.backend.optimization.mean_ms', digits: 2, unit: 'ms' },
    ]));

    cards.append(statCard(report, 'Calibration', [
      { label: 'cam-IMU time offset', key: 'calibration.time_offset_s', ...MS },
      { label: 'estimated online', key: 'calibration.time_offset_estimated', kind: 'bool' },
      { label: 'known offset', key: 'calibration.time_offset_known_s', ...MS },
      { label: 'right trigger offset', key: 'calibration.right_trigger_offset_s', ...MS },
    ]));

    cards.append(statCard(report, 'Mapping and features', [
      { label: 'Gaussians', key: 'mapping.gaussians' },
      { label: 'mapped frames', key: 'mapping.mapped_frames' },
      { label: 'features / frame', key: 'features.mean_features_per_frame', digits: 1 },
      { label: 'stereo checked', key: 'features.stereo_checked' },
      { label: 'stereo accepted', key: 'features.stereo_accepted' },
      { label: 'new features', key: 'features.new_features' },
    ]));
    section(app, 'Summary', cards);
  }

  // ------------------------------------------------------------------ header and health verdict

  const VERDICTS = new Set(['ok', 'warning', 'diverged', 'failed']);

  function healthBox(health) {
    const status = health && typeof health.status === 'string' ? health.status : null;
    const cls = status && VERDICTS.has(status.toLowerCase()) ? status.toLowerCase() : 'unknown';
    const reasons = health && Array.isArray(health.reasons) ? health.reasons : [];
    const verdict = status
      ? el('span', { class: 'gvio-verdict', 'data-gvio-key': 'health.status', text: status })
      : el('span', { class: 'gvio-verdict', text: 'no health data' });
    const detail = reasons.length
      ? el('ul', {}, reasons.map((r) => el('li', { text: String(r) })))
      : el('span', { class: 'gvio-reasons-none', text: status ? 'no health warnings' : '' });
    return el('div', { class: 'gvio-health ' + cls, title: 'report.json: health.status and health.reasons' },
      verdict, detail);
  }

  function renderHeader(app, data, subtitle, health) {
    app.append(el('header', { class: 'gvio-header' },
      el('div', { class: 'gvio-title-block' },
        el('h1', { text: 'gvio ' + (data.kind === 'bench' ? 'bench' : 'run') + ': ' + (data.title || 'untitled') }),
        el('div', { class: 'gvio-sub', text: subtitle })),
      health));
  }

  // ------------------------------------------------------------------ Chart.js plumbing

  /**
   * Draws init / restart events as labelled vertical lines, and spans without a pose as a
   * light band, on time-axis charts: options.plugins.gvioEvents = {events: [{t, kind, label}],
   * bands: [[t0, t1]]}.
   */
  const eventPlugin = {
    id: 'gvioEvents',
    beforeDatasetsDraw(chart, _args, opts) {
      const bands = (opts && opts.bands) || [];
      if (!bands.length) return;
      const { ctx, chartArea: area, scales: { x } } = chart;
      ctx.save();
      ctx.fillStyle = COLOR.noPose;
      for (const [t0, t1] of bands) {
        const a = Math.max(area.left, x.getPixelForValue(t0));
        const b = Math.min(area.right, x.getPixelForValue(t1));
        if (b > a) ctx.fillRect(a, area.top, b - a, area.bottom - area.top);
      }
      ctx.restore();
    },
    afterDatasetsDraw(chart, _args, opts) {
      const events = (opts && opts.events) || [];
      if (!events.length) return;
      const { ctx, chartArea: area, scales: { x } } = chart;
      ctx.save();
      ctx.font = '11px system-ui, sans-serif';
      ctx.lineWidth = 1.5;
      ctx.setLineDash([5, 4]);
      for (const ev of events) {
        const px = x.getPixelForValue(ev.t);
        if (!isNum(px) || px < area.left || px > area.right) continue;
        const color = ev.kind === 'restart' ? COLOR.restart : COLOR.init;
        ctx.strokeStyle = color;
        ctx.beginPath();
        ctx.moveTo(px, area.top);
        ctx.lineTo(px, area.bottom);
        ctx.stroke();
        const full = String(ev.label || ev.kind);
        const label = full.length > 40 ? full.slice(0, 39) + '\u2026' : full; // restart reasons can be long
        ctx.fillStyle = 'rgba(255, 255, 255, 0.85)'; // keeps the label legible over the data
        ctx.fillRect(px + 2, area.top + 1, ctx.measureText(label).width + 4, 14);
        ctx.fillStyle = color;
        ctx.fillText(label, px + 4, area.top + 12);
      }
      ctx.restore();
    },
  };

  /** Marks failed bars of the bench ATE chart: options.plugins.gvioFailMarks = {marks: [[datasetIndex, index]]}. */
  const failPlugin = {
    id: 'gvioFailMarks',
    afterDatasetsDraw(chart, _args, opts) {
      const marks = (opts && opts.marks) || [];
      if (!marks.length) return;
      const { ctx, chartArea: area } = chart;
      ctx.save();
      ctx.font = 'bold 14px system-ui, sans-serif';
      ctx.fillStyle = COLOR.restart;
      ctx.textAlign = 'center';
      for (const [ds, index] of marks) {
        const bar = chart.getDatasetMeta(ds).data[index];
        if (bar && chart.isDatasetVisible(ds)) ctx.fillText('\u2717', bar.x, area.bottom - 6);
      }
      ctx.restore();
    },
  };

  /**
   * Interaction mode 'gvioNearestEach': the nearest point of every visible dataset within 30 px
   * (a trajectory's tooltip shows the estimate and the ground truth there).
   */
  function nearestEach(chart, e) {
    const items = [];
    chart.data.datasets.forEach((_, datasetIndex) => {
      if (!chart.isDatasetVisible(datasetIndex)) return;
      let best = null, bestD2 = 30 * 30;
      chart.getDatasetMeta(datasetIndex).data.forEach((element, index) => {
        const d2 = (element.x - e.x) ** 2 + (element.y - e.y) ** 2;
        if (d2 < bestD2) { bestD2 = d2; best = { element, datasetIndex, index }; }
      });
      if (best) items.push(best);
    });
    return items;
  }

  function zoomOptions(mode) {
    return {
      zoom: { wheel: { enabled: true }, pinch: { enabled: true }, mode },
      pan: { enabled: true, mode },
    };
  }

  function baseOptions(o) {
    return {
      animation: false,
      responsive: true,
      maintainAspectRatio: false,
      interaction: { mode: 'nearest', intersect: false, axis: o.axis || 'x' },
      plugins: {
        legend: { position: 'bottom', labels: { boxWidth: 14, boxHeight: 3, sort: (a, b) => a.datasetIndex - b.datasetIndex } },
        tooltip: { callbacks: o.tooltip || {} },
        zoom: zoomOptions(o.zoom || 'xy'),
        gvioEvents: o.events || {},
        gvioFailMarks: o.failMarks || {},
      },
      scales: {
        x: Object.assign({ type: 'linear', title: { display: true, text: o.xTitle } }, o.x || {}),
        y: Object.assign({ title: { display: true, text: o.yTitle } }, o.y || {}),
      },
    };
  }

  function lineDataset(label, data, color, extra) {
    return Object.assign({ label, data, borderColor: color, backgroundColor: color, borderWidth: 1.5,
      pointRadius: 0, pointHoverRadius: 4, showLine: true, fill: false }, extra || {});
  }

  /**
   * A chart card in `grid`: title, reset-zoom button (or double-click), canvas with a Chart of
   * `config`; without data (`config` null) the card shows `emptyText` instead. opts: {tall,
   * height (px), equalAspect (data bounds: keep metres equally long on both axes)}.
   */
  function chartCard(grid, title, config, emptyText, opts) {
    const options = opts || {};
    const head = el('div', { class: 'gvio-chart-head' }, el('h3', { text: title }));
    const card = el('div', { class: 'gvio-card' }, head);
    grid.append(card);
    if (!config) {
      card.append(emptyNote(emptyText || 'no data'));
      return null;
    }
    const box = el('div', { class: 'gvio-chart-box' + (options.tall ? ' tall' : '') });
    if (options.height) box.style.height = options.height + 'px';
    const canvas = el('canvas', { 'aria-label': title, role: 'img' });
    box.append(canvas);
    card.append(box);
    const chart = new Chart(canvas, config);
    window.GVIO_CHARTS.push(chart);
    const reset = () => {
      chart.resetZoom('none');
      if (chart.$gvioEqualAspect) equalAspect(chart);
    };
    head.append(el('button', { class: 'gvio-button', type: 'button', title: 'or double-click the chart', onclick: reset },
      'reset zoom'));
    canvas.addEventListener('dblclick', reset);
    if (options.equalAspect) {
      chart.$gvioEqualAspect = options.equalAspect;
      equalAspect(chart);
    }
    return chart;
  }

  /**
   * Sets the x / y limits so that a metre is as long on both axes (a trajectory drawn to
   * scale). chart.$gvioEqualAspect = the data's bounds {x0, x1, y0, y1}.
   */
  const MIN_SPAN_M = 0.1; // a trajectory shorter than this is shown 10 cm wide

  function equalAspect(chart) {
    const b = chart.$gvioEqualAspect;
    for (let pass = 0; pass < 2; pass++) { // tick labels change the chart area: settle twice
      const area = chart.chartArea;
      if (!area || area.right <= area.left || area.bottom <= area.top) return;
      const w = area.right - area.left, h = area.bottom - area.top;
      const perPixel = Math.max((b.x1 - b.x0) / w, (b.y1 - b.y0) / h, MIN_SPAN_M / Math.min(w, h)) * 1.08;
      const cx = (b.x0 + b.x1) / 2, cy = (b.y0 + b.y1) / 2;
      Object.assign(chart.options.scales.x, { min: cx - perPixel * w / 2, max: cx + perPixel * w / 2 });
      Object.assign(chart.options.scales.y, { min: cy - perPixel * h / 2, max: cy + perPixel * h / 2 });
      chart.update('none');
    }
  }

  function bounds(pointLists) {
    const b = { x0: Infinity, x1: -Infinity, y0: Infinity, y1: -Infinity };
    for (const list of pointLists) {
      for (const p of list) {
        b.x0 = Math.min(b.x0, p.x); b.x1 = Math.max(b.x1, p.x);
        b.y0 = Math.min(b.y0, p.y); b.y1 = Math.max(b.y1, p.y);
      }
    }
    return b;
  }

  // ------------------------------------------------------------------ run: charts

  /** Spans of frames without a pose (status 0) as [t0, t1] pairs. */
  function noPoseBands(frames) {
    if (!frames || !Array.isArray(frames.status) || !Array.isArray(frames.t)) return [];
    const bands = [];
    let start = null;
    frames.status.forEach((s, i) => {
      const t = frames.t[i];
      if (s === 0 && start === null) start = t;
      if (s !== 0 && start !== null) { bands.push([start, t]); start = null; }
    });
    if (start !== null) bands.push([start, frames.t[frames.t.length - 1]]);
    return bands;
  }

  function trajectoryTooltip() {
    return {
      label(item) {
        const p = item.raw;
        const t = isNum(p.t) ? 't ' + p.t.toFixed(2) + ' s, ' : '';
        return item.dataset.label + ': ' + t + '(' + p.x.toFixed(3) + ', ' + p.y.toFixed(3) + ') m';
      },
    };
  }

  /** Top (x-y) or side (x-z) view of the estimate and the ground truth, drawn to scale. */
  function trajectoryChart(grid, data, axis, title) {
    const est = columns(data.trajectory, 'x');
    const gt = columns(data.ground_truth, 'x');
    const estPts = est ? points(est, 'x', axis, 't') : [];
    const gtPts = gt ? points(gt, 'x', axis, 't') : [];
    if (!estPts.length && !gtPts.length) return chartCard(grid, title, null, 'no trajectory');
    // lower `order` is drawn on top: the estimate over a wider, lighter ground truth
    const datasets = [];
    if (gtPts.length) datasets.push(lineDataset('ground truth', gtPts, COLOR.truthWide, { borderWidth: 4, order: 3 }));
    if (estPts.length) {
      datasets.push(lineDataset('estimate', estPts, COLOR.estimate, { borderWidth: 1.8, order: 2 }));
      datasets.push({ label: 'start', data: [estPts[0]], pointRadius: 5, order: 1,
        borderColor: COLOR.start, backgroundColor: COLOR.start });
    }
    const noBounds = { ticks: { includeBounds: false } }; // no odd tick labels at the fitted limits
    const config = {
      type: 'scatter',
      data: { datasets },
      options: baseOptions({ xTitle: 'x [m]', yTitle: axis + ' [m]', axis: 'xy', tooltip: trajectoryTooltip(),
        x: noBounds, y: noBounds }),
    };
    config.options.interaction = { mode: 'gvioNearestEach', intersect: false };
    config.options.onResize = (chart) => requestAnimationFrame(() => chart.$gvioEqualAspect && equalAspect(chart));
    return chartCard(grid, title, config, null, { tall: true, equalAspect: bounds([estPts, gtPts]) });
  }

  function timeChart(grid, title, datasets, yTitle, events, emptyText) {
    const usable = datasets.filter((d) => d.data.length);
    if (!usable.length) return chartCard(grid, title, null, emptyText);
    return chartCard(grid, title, {
      type: 'scatter',
      data: { datasets: usable },
      options: baseOptions({ xTitle: 'time [s]', yTitle, zoom: 'x', events,
        tooltip: { label: (item) => item.dataset.label + ': ' + shortNumber(item.raw.y) + ' at ' +
          item.raw.x.toFixed(2) + ' s' } }),
    }, emptyText);
  }

  function rpeChart(grid, data) {
    const rows = Array.isArray(data.rpe) ? data.rpe.filter((r) => r && isNum(r.delta_m)) : [];
    const withPairs = rows.filter((r) => r.pairs > 0);
    const title = 'Relative pose error per distance';
    if (!withPairs.length) {
      const why = rows.length ? 'no RPE pairs (trajectory shorter than the distances)' : 'no ground truth';
      return chartCard(grid, title, null, why);
    }
    const labels = rows.map((r) => r.delta_m + ' m (' + r.pairs + ' pairs)');
    const val = (r, k) => (r.pairs > 0 && isNum(r[k]) ? r[k] : null);
    const options = baseOptions({ xTitle: 'distance', yTitle: 'translation RMSE [m]', zoom: 'y',
      x: { type: 'category' }, y: { beginAtZero: true } });
    options.interaction = { mode: 'index', intersect: true };
    options.scales.y1 = { position: 'right', beginAtZero: true, grid: { drawOnChartArea: false },
      title: { display: true, text: 'rotation RMSE [deg]' } };
    return chartCard(grid, title, {
      type: 'bar',
      data: {
        labels,
        datasets: [
          { label: 'translation RMSE [m]', data: rows.map((r) => val(r, 'trans_rmse_m')), backgroundColor: COLOR.trans },
          { label: 'translation mean [m]', data: rows.map((r) => val(r, 'trans_mean_m')), backgroundColor: '#ffa94d' },
          { label: 'rotation RMSE [deg]', data: rows.map((r) => val(r, 'rot_rmse_deg')), backgroundColor: COLOR.rot,
            yAxisID: 'y1' },
        ],
      },
      options,
    });
  }

  function timerChart(grid, data) {
    const timers = Array.isArray(data.timers) ? data.timers.filter((t) => t && t.name && isNum(t.mean_ms)) : [];
    const title = 'Timing breakdown (mean per call)';
    if (!timers.length) return chartCard(grid, title, null, 'no timers');
    timers.sort((a, b) => a.name.localeCompare(b.name));
    const options = baseOptions({ xTitle: 'ms', yTitle: '', zoom: 'x', axis: 'y',
      x: { beginAtZero: true }, y: { type: 'category' },
      tooltip: {
        label(item) {
          const t = timers[item.dataIndex];
          return 'mean ' + fixed(t.mean_ms, 2) + ' ms, std ' + fixed(t.std_ms, 2) + ', max ' + fixed(t.max_ms, 2) +
            ' ms, ' + (t.count ?? '?') + ' calls, total ' + fixed(t.total_ms, 0) + ' ms';
        },
      } });
    options.indexAxis = 'y';
    options.plugins.legend.display = false;
    return chartCard(grid, title, {
      type: 'bar',
      data: {
        labels: timers.map((t) => t.name),
        datasets: [{ label: 'mean [ms]', data: timers.map((t) => t.mean_ms),
          backgroundColor: timers.map((t) => groupColor(t.name)) }],
      },
      options,
    }, null, { height: Math.max(260, 22 * timers.length + 70) });
  }

  function groupColor(name) {
    const group = name.split('.')[0];
    return { frontend: COLOR.frontend, backend: COLOR.backend, mapping: '#2f9e44', pipeline: '#7048e8' }[group] || '#868e96';
  }

  function frameSeries(frames, names) {
    return names.map(([name, label], i) => lineDataset(label, series(frames, name), COLOR.series[i % COLOR.series.length]));
  }

  /** A section holding a grid of chart cards; returns the grid. */
  function chartSection(app, title, hint) {
    const grid = el('div', { class: 'gvio-grid' });
    section(app, title, hint ? el('p', { class: 'gvio-hint', text: hint }) : null, grid);
    return grid;
  }

  function timeOffsetChart(grid, report, events) {
    const hist = get(report, 'calibration.time_offset_history');
    const pts = Array.isArray(hist) ? hist.filter((h) => Array.isArray(h) && isNum(h[0]) && isNum(h[1]))
      .map((h) => ({ x: h[0], y: h[1] * 1000 })) : [];
    return timeChart(grid, 'Camera-IMU time offset (online estimate)',
      [lineDataset('time offset [ms]', pts, '#0c8599', { pointRadius: 3 })], 'offset [ms]', events,
      'no online time-offset estimate');
  }

  function renderRunCharts(app, data) {
    const report = data.report || {};
    const frames = columns(data.frames, 't');
    const errors = columns(data.errors, 't');
    const events = { events: Array.isArray(data.events) ? data.events.filter((e) => e && isNum(e.t)) : [],
      bands: noPoseBands(frames) };
    const noGt = 'no ground truth', noFrames = 'no per-frame data';
    const frameSets = (names) => (frames ? frameSeries(frames, names) : []);
    const errorSet = (name, label, color) => (errors ? [lineDataset(label, series(errors, name), color)] : []);

    const frameNote = data.aligned ? 'ground-truth frame (estimate SE(3)-aligned)' : 'estimator world frame (not aligned)';
    let grid = chartSection(app, 'Trajectory', frameNote + '. Wheel or pinch: zoom; drag: pan; double-click: reset.');
    guarded('top view', () => trajectoryChart(grid, data, 'y', 'Top view (x-y)'));
    guarded('side view', () => trajectoryChart(grid, data, 'z', 'Side view (x-z)'));

    grid = chartSection(app, 'Errors', 'Green dashed line: initialization; red: restart; shaded: frames without a pose.');
    guarded('position error', () => timeChart(grid, 'Position error',
      errorSet('trans_m', 'position error [m]', COLOR.trans), 'error [m]', events, noGt));
    guarded('rotation error', () => timeChart(grid, 'Rotation error',
      errorSet('rot_deg', 'rotation error [deg]', COLOR.rot), 'error [deg]', events, noGt));
    guarded('RPE', () => rpeChart(grid, data));
    guarded('time offset', () => timeOffsetChart(grid, report, events));

    grid = chartSection(app, 'Timing');
    guarded('timing per frame', () => timeChart(grid, 'Time per frame', frameSets([
      ['frontend_ms', 'front-end [ms]'], ['backend_ms', 'back-end [ms]']]), 'ms', events, noFrames));
    guarded('timers', () => timerChart(grid, data));

    grid = chartSection(app, 'Features');
    guarded('features', () => timeChart(grid, 'Features per frame', frameSets([
      ['features', 'features'], ['tracked', 'tracked'], ['new', 'new'], ['with_right', 'with right match']]),
    'count', events, noFrames));
    guarded('stereo gates', () => timeChart(grid, 'Stereo checks and rejections per frame', frameSets([
      ['checked', 'checked'], ['accepted', 'accepted'], ['rej_uncertainty', 'rejected: uncertainty'],
      ['rej_epipolar', 'rejected: epipolar'], ['rej_depth', 'rejected: depth'], ['invalid', 'invalid']]),
    'count', events, noFrames));
  }

  // ------------------------------------------------------------------ run: 3D view

  function blobUrl(elementId) {
    const node = document.getElementById(elementId);
    if (!node) throw new Error('missing <script id="' + elementId + '">');
    return URL.createObjectURL(new Blob([node.textContent], { type: 'text/javascript' }));
  }

  /** Maps the bare module names to Blob URLs of the inlined module texts (once, before any import). */
  function installImportMap() {
    const map = {
      imports: {
        three: blobUrl('gvio-lib-three'),
        'three/addons/controls/OrbitControls.js': blobUrl('gvio-lib-orbit'),
        '@mkkellogg/gaussian-splats-3d': blobUrl('gvio-lib-splats'),
      },
    };
    document.head.append(el('script', { type: 'importmap', text: JSON.stringify(map) }));
  }

  /** The 3D view's section and container (drawn later by load3d). */
  function view3dSection(app) {
    const container = el('div', { class: 'gvio-view3d', id: 'gvio-view3d-container' });
    section(app, '3D view', el('div', { class: 'gvio-card' }, container));
    return container;
  }

  async function load3d(container, data) {
    try {
      installImportMap();
      const mod = await import(blobUrl('gvio-view3d'));
      stage('modules_ms');
      const view = await mod.draw3d(container, data, { onError: recordError });
      window.GVIO_VIEW3D = view && view.canvas ? view.canvas : container.querySelector('canvas');
    } catch (err) {
      recordError('3D view', err);
      container.append(el('div', { class: 'gvio-empty', text: '3D view unavailable: ' + (err && err.message) }));
    }
  }

  function renderConfig(app, data) {
    if (typeof data.config !== 'string' || !data.config) return;
    section(app, 'Configuration', el('details', { class: 'gvio-config' },
      el('summary', { text: 'resolved configuration (config.yaml, ' + data.config.split('\n').length + ' lines)' }),
      el('pre', { text: data.config })));
  }

  async function renderRun(app, data) {
    const report = data.report || {};
    const sub = [data.generator, report.dataset ? 'dataset ' + report.dataset : null,
      isNum(get(report, 'frames.processed')) ? report.frames.processed + ' frames' : null].filter(Boolean).join(' \u00b7 ');
    guarded('header', () => renderHeader(app, data, sub, healthBox(report.health)));
    guarded('summary', () => renderSummary(app, report));
    guarded('charts', () => renderRunCharts(app, data));
    const container = view3dSection(app);
    guarded('configuration', () => renderConfig(app, data));
    stage('charts_ms');
    await load3d(container, data);
    stage('view3d_ms');
  }

  // ------------------------------------------------------------------ bench

  /** Splits Markdown text into blocks: {table: {header, rows}} or {text}. */
  function parseMarkdown(md) {
    const blocks = [];
    let table = null;
    const cells = (line) => line.trim().replace(/^\|/, '').replace(/\|$/, '').split('|').map((c) => c.trim());
    for (const line of String(md).split('\n')) {
      const isRow = /^\s*\|/.test(line);
      if (!isRow) {
        table = null;
        if (line.trim()) blocks.push({ text: line.trim() });
        continue;
      }
      if (!table) {
        table = { header: cells(line), rows: [] };
        blocks.push({ table });
      } else if (/^\s*\|?\s*:?-{2,}/.test(line)) {
        continue; // the separator row
      } else {
        table.rows.push(cells(line));
      }
    }
    return blocks;
  }

  function markdownTables(md, source) {
    const wrap = el('div', {});
    for (const block of parseMarkdown(md)) {
      if (block.text) {
        wrap.append(el('p', { class: 'gvio-note', text: block.text }));
        continue;
      }
      const t = block.table;
      wrap.append(el('div', { class: 'gvio-table-wrap' }, el('table', { class: 'gvio-table', 'data-gvio-md': source },
        el('thead', {}, el('tr', {}, t.header.map((h) => el('th', { text: h })))),
        el('tbody', {}, t.rows.map((r) => el('tr', {}, r.map((c) =>
          el('td', { class: /^X\*?$/.test(c) ? 'gvio-fail' : null, text: c }))))))));
    }
    return wrap;
  }

  const RUN_COLUMNS = ['dataset', 'config', 'run', 'success', 'ate_rmse_m', 'frames', 'with_pose', 'failures', 'fps', 'wall_s'];

  function runsTable(runs) {
    const fmt = (k, v) => {
      if (v === null || v === undefined) return k === 'ate_rmse_m' ? 'failed' : 'n/a';
      if (k === 'success') return v ? 'yes' : 'no';
      if (k === 'ate_rmse_m') return isNum(v) ? v.toFixed(4) : String(v);
      if (k === 'fps' || k === 'wall_s') return isNum(v) ? v.toFixed(2) : String(v);
      return String(v);
    };
    return el('div', { class: 'gvio-table-wrap' }, el('table', { class: 'gvio-table', id: 'gvio-runs-table' },
      el('thead', {}, el('tr', {}, RUN_COLUMNS.map((c) => el('th', { class: isTextColumn(c) ? 'gvio-text' : null, text: c })))),
      el('tbody', {}, runs.map((r) => el('tr', {}, RUN_COLUMNS.map((c) =>
        el('td', { class: runCellClass(c, r), text: fmt(c, r[c]) })))))));
  }

  function isTextColumn(column) { return column === 'dataset' || column === 'config'; }

  function runCellClass(column, run) {
    if ((column === 'success' && !run.success) || (column === 'ate_rmse_m' && !isNum(run[column]))) return 'gvio-fail';
    return isTextColumn(column) ? 'gvio-text' : null;
  }

  function unique(values) { return [...new Set(values)]; }
  function mean(values) { const v = values.filter(isNum); return v.length ? v.reduce((a, b) => a + b, 0) / v.length : null; }

  /** Per (dataset, config): mean ATE over successful runs, and run / success counts. */
  function benchCells(runs) {
    const cells = new Map();
    for (const r of runs) {
      const key = r.dataset + '\u0000' + r.config;
      if (!cells.has(key)) cells.set(key, { runs: 0, ok: 0, ate: [] });
      const c = cells.get(key);
      c.runs++;
      if (r.success) { c.ok++; c.ate.push(r.ate_rmse_m); }
    }
    return (dataset, config) => cells.get(dataset + '\u0000' + config) || null;
  }

  function benchAteChart(grid, runs, datasets, configs) {
    const title = 'ATE RMSE per dataset and config (\u2717: every run failed)';
    if (!runs.length) return chartCard(grid, title, null, 'no runs');
    const cell = benchCells(runs);
    const marks = [];
    const chartSets = configs.map((config, ci) => ({
      label: config,
      backgroundColor: COLOR.series[ci % COLOR.series.length],
      data: datasets.map((d, di) => {
        const c = cell(d, config);
        const m = c ? mean(c.ate) : null;
        if (c && (m === null || m <= 0)) marks.push([ci, di]);
        return m !== null && m > 0 ? m : null;
      }),
    }));
    const options = baseOptions({ xTitle: 'dataset', yTitle: 'ATE RMSE [m] (log)', zoom: 'y', failMarks: { marks },
      x: { type: 'category' }, y: { type: 'logarithmic' },
      tooltip: {
        label(item) {
          const c = cell(datasets[item.dataIndex], configs[item.datasetIndex]);
          const v = item.raw;
          return configs[item.datasetIndex] + ': ' + (isNum(v) ? v.toFixed(4) + ' m' : 'failed') +
            (c ? ' (' + c.ok + '/' + c.runs + ' runs succeeded)' : '');
        },
      } });
    return chartCard(grid, title, { type: 'bar', data: { labels: datasets, datasets: chartSets }, options },
      null, { tall: true });
  }

  function perConfigBar(grid, title, configs, values, yTitle, tooltip) {
    if (!values.some(isNum)) return chartCard(grid, title, null, 'no data');
    const options = baseOptions({ xTitle: 'config', yTitle, zoom: 'y', x: { type: 'category' },
      y: { beginAtZero: true }, tooltip: { label: tooltip } });
    options.plugins.legend.display = false;
    return chartCard(grid, title, {
      type: 'bar',
      data: { labels: configs, datasets: [{ label: yTitle, data: values,
        backgroundColor: configs.map((_, i) => COLOR.series[i % COLOR.series.length]) }] },
      options,
    });
  }

  function renderBenchCharts(app, runs) {
    const datasets = unique(runs.map((r) => r.dataset));
    const configs = unique(runs.map((r) => r.config));
    const sec = section(app, 'Charts');
    const wide = el('div', { class: 'gvio-grid' });
    const grid = el('div', { class: 'gvio-grid gvio-spaced' });
    sec.append(wide, grid);
    guarded('bench ATE', () => benchAteChart(wide, runs, datasets, configs));
    const byConfig = (c) => runs.filter((r) => r.config === c);
    const fps = configs.map((c) => mean(byConfig(c).map((r) => r.fps)));
    guarded('bench fps', () => perConfigBar(grid, 'Speed: mean frames per second', configs, fps, 'fps',
      (item) => fixed(item.raw, 2) + ' fps (' + fixed(1000 / item.raw, 1) + ' ms a frame)'));
    const rate = configs.map((c) => { const rs = byConfig(c); return 100 * rs.filter((r) => r.success).length / rs.length; });
    guarded('bench success', () => perConfigBar(grid, 'Success rate', configs, rate, 'successful runs [%]', (item) => {
      const rs = byConfig(configs[item.dataIndex]);
      return fixed(item.raw, 1) + ' % (' + rs.filter((r) => r.success).length + '/' + rs.length + ' runs)';
    }));
  }

  function renderBench(app, data) {
    const bench = data.bench || {};
    const runs = Array.isArray(bench.runs) ? bench.runs.filter((r) => r && r.dataset !== undefined) : [];
    const ok = runs.filter((r) => r.success).length;
    const sub = [data.generator, runs.length + ' runs', unique(runs.map((r) => r.dataset)).length + ' datasets',
      unique(runs.map((r) => r.config)).length + ' configs'].join(' \u00b7 ');
    const status = runs.length && ok === runs.length ? 'ok' : (ok ? 'warning' : 'failed');
    const verdict = el('div', { class: 'gvio-health ' + status },
      el('span', { class: 'gvio-verdict', text: ok + '/' + runs.length }),
      el('span', { class: 'gvio-reasons-none', text: 'runs succeeded' }));
    guarded('header', () => renderHeader(app, data, sub, verdict));
    guarded('bench charts', () => renderBenchCharts(app, runs));
    guarded('bench tables', () => {
      const card = (title, body) => el('div', { class: 'gvio-card gvio-spaced' }, el('h3', { text: title }), body);
      const sec = section(app, 'Tables');
      if (bench.table_md) sec.append(card('ATE RMSE (table.md)', markdownTables(bench.table_md, 'table_md')));
      if (bench.timing_md) sec.append(card('Timing (timing.md)', markdownTables(bench.timing_md, 'timing_md')));
      sec.append(card('All runs (runs.csv)', runs.length ? runsTable(runs) : emptyNote('no runs')));
    });
  }

  // ------------------------------------------------------------------ main

  function readData() {
    const node = document.getElementById('gvio-data');
    if (!node) throw new Error('no <script id="gvio-data"> in the page');
    return JSON.parse(node.textContent);
  }

  function markReady() {
    window.GVIO_READY_MS = performance.now();
    window.GVIO_READY = true;
    document.documentElement.setAttribute('data-gvio-ready', 'true');
  }

  async function main() {
    const app = document.getElementById('gvio-app') || document.body.appendChild(el('div', { id: 'gvio-app' }));
    errorBox = el('pre', { class: 'gvio-errors', hidden: true, id: 'gvio-errors' });
    app.append(errorBox); // at the top, where the reader sees it
    showErrors(); // errors caught before the page existed
    try {
      if (typeof Chart === 'undefined') throw new Error('Chart.js did not load');
      Chart.register(eventPlugin, failPlugin);
      Chart.Interaction.modes.gvioNearestEach = nearestEach;
      const data = readData();
      stage('data_ms');
      if (data.kind === 'bench') {
        renderBench(app, data);
        stage('charts_ms');
      } else {
        await renderRun(app, data);
      }
      app.append(el('footer', { class: 'gvio-footer', text: (data.generator || 'gvio') + ' \u00b7 self-contained report' }));
    } catch (err) {
      recordError('report', err);
    }
    markReady();
  }

  main();
})();
