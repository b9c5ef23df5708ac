/* gvio report.html: the 3D view (an ES module; report.js imports it from a Blob URL, with
 * "three", "three/addons/controls/OrbitControls.js" and "@mkkellogg/gaussian-splats-3d" mapped to
 * the inlined libraries).
 *
 * draw3d(container, data, {onError}) draws the estimate (orange tube), the ground truth (grey),
 * the landmarks (points), the Gaussian map (splats, gaussian-splats-3d's DropInViewer in the same
 * scene) and, on a checkbox, the 3-sigma ellipsoids; z is up. It resolves once a frame with
 * everything loaded has been rendered, with {canvas, stats}; a splat failure is passed to onError
 * and the rest is still drawn. window.GVIO_VIEW3D_STATS describes what was drawn (for the test).
 */
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import * as GS from '@mkkellogg/gaussian-splats-3d';

/** Colours; the test looks for TRAJECTORY_COLOR in a screenshot of the canvas. */
export const TRAJECTORY_COLOR = '#ff8800';
const COLOR = {
  estimate: TRAJECTORY_COLOR,
  truth: '#a7adb5',
  landmarks: '#7fd3ff',
  ellipsoids: '#69db7c',
  start: '#51cf66',
  background: '#15181e',
};

const SPLAT_SORT_TIMEOUT_MS = 20000;

// ------------------------------------------------------------------ data helpers

/** {x, y, z} columns (or rows of {x, y, z}) as THREE.Vector3s; non-finite entries dropped. */
function vectors(value) {
  if (!value || typeof value !== 'object') return [];
  const rows = Array.isArray(value) ? value : null;
  const n = rows ? rows.length : Math.min(...['x', 'y', 'z'].map((k) => (Array.isArray(value[k]) ? value[k].length : 0)));
  const out = [];
  for (let i = 0; i < n; i++) {
    const x = rows ? rows[i]?.x : value.x[i], y = rows ? rows[i]?.y : value.y[i], z = rows ? rows[i]?.z : value.z[i];
    if ([x, y, z].every(Number.isFinite)) out.push(new THREE.Vector3(x, y, z));
  }
  return out;
}

function base64ToBytes(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return bytes;
}

// ------------------------------------------------------------------ renderer, camera, loop

/** The renderer, scene, camera and controls, with an on-demand render loop. */
function createView(container) {
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setClearColor(new THREE.Color(COLOR.background), 1);
  renderer.domElement.setAttribute('data-gvio-trajectory-color', TRAJECTORY_COLOR);
  container.append(renderer.domElement);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(50, 1, 0.01, 1000);
  camera.up.set(0, 0, 1); // the world frame has gravity along -z
  const controls = new OrbitControls(camera, renderer.domElement);

  const view = { renderer, scene, camera, controls, splatViewer: null, frames: 0, dirty: true, waiters: [] };
  view.invalidate = () => { view.dirty = true; };
  view.nextFrame = () => new Promise((resolve) => { view.waiters.push(resolve); view.dirty = true; });
  controls.addEventListener('change', view.invalidate);

  const resize = () => {
    const w = Math.max(1, container.clientWidth), h = Math.max(1, container.clientHeight);
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    view.invalidate();
  };
  resize();
  new ResizeObserver(resize).observe(container);

  const frame = () => {
    requestAnimationFrame(frame);
    const sv = view.splatViewer;
    if (sv && sv.renderNextFrame) { // a splat sort finished: draw its result
      sv.renderNextFrame = false;
      view.dirty = true;
    }
    if (!view.dirty) return;
    view.dirty = false;
    renderer.render(scene, camera);
    view.frames++;
    view.waiters.splice(0).forEach((resolve) => resolve());
  };
  requestAnimationFrame(frame);
  return view;
}

/**
 * Looks at the box's centre from above, far enough to see all of it. With a map, from the side
 * away from the map's centroid (looking across the trajectory at the mapped scene, much as the
 * cameras saw it); without one, from -x -y.
 */
function frameCamera(view, box, mapCentroid) {
  const center = box.getCenter(new THREE.Vector3());
  const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 0.25);
  const away = mapCentroid ? center.clone().sub(mapCentroid).setZ(0) : new THREE.Vector3();
  const horizontal = away.length() > 1e-3 ? away.normalize() : new THREE.Vector3(-0.5, -0.85, 0).normalize();
  const dir = horizontal.multiplyScalar(0.75).setZ(0.66).normalize(); // about 40 degrees above the horizon
  const dist = (radius / Math.sin(THREE.MathUtils.degToRad(view.camera.fov / 2))) * 1.15;
  view.camera.position.copy(center).addScaledVector(dir, dist);
  view.camera.near = dist / 200;
  view.camera.far = dist * 60;
  view.camera.updateProjectionMatrix();
  view.controls.target.copy(center);
  view.controls.update();
}

// ------------------------------------------------------------------ scene content

/**
 * A polyline as a tube (WebGL lines are 1 px wide). Drawn after the splats and without a depth
 * test, so the trajectory stays visible inside the map.
 */
function tube(points, radius, color, renderOrder) {
  const path = new THREE.CurvePath();
  for (let i = 1; i < points.length; i++) {
    if (points[i].distanceTo(points[i - 1]) > 0) path.add(new THREE.LineCurve3(points[i - 1], points[i]));
  }
  if (!path.curves.length) return null;
  const geometry = new THREE.TubeGeometry(path, Math.min(path.curves.length * 2, 20000), radius, 6, false);
  const material = new THREE.MeshBasicMaterial({ color, transparent: true, depthTest: false, depthWrite: false });
  const mesh = new THREE.Mesh(geometry, material);
  mesh.renderOrder = renderOrder;
  return mesh;
}

function marker(position, radius, color) {
  const mesh = new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 12),
    new THREE.MeshBasicMaterial({ color, transparent: true, depthTest: false, depthWrite: false }));
  mesh.position.copy(position);
  mesh.renderOrder = 12;
  return mesh;
}

function pointCloud(points, color) {
  const geometry = new THREE.BufferGeometry().setFromPoints(points);
  const material = new THREE.PointsMaterial({ color, size: 2.5, sizeAttenuation: false, transparent: true, opacity: 0.9 });
  const cloud = new THREE.Points(geometry, material);
  cloud.renderOrder = 5; // over the splats (which do not write depth)
  return cloud;
}

/** 3-sigma ellipsoids as wireframe spheres: unit sphere scaled by s, rotated by q (w x y z), at c. */
function ellipsoidMesh(ellipsoids) {
  const valid = ellipsoids.filter((e) => e && [e.c, e.q, e.s].every((a) => Array.isArray(a) && a.every(Number.isFinite)));
  if (!valid.length) return null;
  const material = new THREE.MeshBasicMaterial({ color: COLOR.ellipsoids, wireframe: true, transparent: true, opacity: 0.55 });
  const mesh = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 14, 8), material, valid.length);
  const m = new THREE.Matrix4();
  valid.forEach((e, i) => {
    const q = new THREE.Quaternion(e.q[1], e.q[2], e.q[3], e.q[0]).normalize();
    m.compose(new THREE.Vector3(...e.c), q, new THREE.Vector3(...e.s));
    mesh.setMatrixAt(i, m);
  });
  mesh.renderOrder = 6;
  mesh.frustumCulled = false;
  return mesh;
}

function lineRadius(box) {
  return Math.max(box.getSize(new THREE.Vector3()).length() * 0.0035, 0.002);
}

// ------------------------------------------------------------------ Gaussian splats

/**
 * Loads the map's .splat bytes (antimatter15 layout, 32 bytes a Gaussian) into a DropInViewer in view.scene.
 * Options for a page opened from file:// without cross-origin isolation: no SharedArrayBuffer
 * (sharedMemoryForWorkers: false) and so no GPU distance pre-pass (gpuAcceleratedSort: false);
 * the format given explicitly (a Blob URL has no file extension); no loading UI (drop-in mode
 * has no root element of its own); the float sort (outdoor maps are large); the scene shown at
 * once (SceneRevealMode.Instant: no fade-in to wait for). The sort worker is the library's own
 * Blob-URL worker with inlined WASM, so it needs no file either.
 */
async function addSplats(view, bytes) {
  const url = URL.createObjectURL(new Blob([bytes], { type: 'application/octet-stream' }));
  const splats = new GS.DropInViewer({
    gpuAcceleratedSort: false,
    sharedMemoryForWorkers: false,
    integerBasedSort: false, // the integer sort (coordinates in mm, int32) overflows beyond a few hundred metres
    dynamicScene: false,
    sphericalHarmonicsDegree: 0,
    sceneRevealMode: GS.SceneRevealMode.Instant,
    logLevel: GS.LogLevel.None,
  });
  view.scene.add(splats);
  view.splatViewer = splats.viewer;
  await view.nextFrame(); // its first onBeforeRender initializes the viewer with our renderer and camera
  try {
    await splats.addSplatScene(url, {
      format: GS.SceneFormat.Splat,
      showLoadingUI: false,
      progressiveLoad: false,
      splatAlphaRemovalThreshold: 1,
    });
  } finally {
    URL.revokeObjectURL(url);
  }
  await waitForSort(view);
  return splats;
}

/**
 * Renders frames until the splats are drawable and no sort is pending (addSplatScene resolves
 * after the first sort when the viewer was initialized; this covers the other cases).
 */
async function waitForSort(view) {
  const sv = view.splatViewer;
  const start = performance.now();
  for (let frames = 0; performance.now() - start < SPLAT_SORT_TIMEOUT_MS; frames++) {
    await view.nextFrame();
    if (frames >= 1 && sv.splatRenderReady && !sv.sortRunning) return true;
  }
  return false;
}

/** data.map's .splat bytes, checked. */
function splatBytes(map) {
  if (map.format && map.format !== 'splat') throw new Error('unsupported map format ' + map.format);
  const bytes = base64ToBytes(map.base64);
  if (!bytes.length || bytes.length % 32) throw new Error('map.base64: ' + bytes.length + ' bytes, not a multiple of 32');
  return bytes;
}

/** Mean position of the Gaussians (positions: the first 3 floats of each 32-byte row). */
function splatCentroid(bytes) {
  const f = new Float32Array(bytes.buffer, bytes.byteOffset, bytes.length / 4);
  const sum = new THREE.Vector3();
  let n = 0;
  for (let i = 0; i < f.length; i += 8) {
    if (Number.isFinite(f[i]) && Number.isFinite(f[i + 1]) && Number.isFinite(f[i + 2])) {
      sum.x += f[i]; sum.y += f[i + 1]; sum.z += f[i + 2]; n++;
    }
  }
  return n ? sum.divideScalar(n) : null;
}

// ------------------------------------------------------------------ legend and toggles

function overlay(container, entries) {
  const box = document.createElement('div');
  box.className = 'gvio-overlay';
  for (const e of entries) {
    const label = document.createElement('label');
    const swatch = document.createElement('span');
    swatch.className = 'gvio-swatch' + (e.dot ? ' dot' : '');
    swatch.style.background = e.color;
    if (e.toggle) {
      const check = document.createElement('input');
      check.type = 'checkbox';
      check.checked = e.checked;
      check.dataset.gvioToggle = e.id;
      check.addEventListener('change', () => e.toggle(check.checked));
      label.append(check, ' ');
    }
    label.append(swatch, e.text);
    box.append(label);
  }
  container.append(box);
  return box;
}

function statusLine(container) {
  const line = document.createElement('div');
  line.className = 'gvio-status';
  container.append(line);
  return line;
}

// ------------------------------------------------------------------ entry point

/** Adds the lines, landmarks and (hidden) ellipsoids; returns {groups, box, counts}. */
function buildScene(view, data) {
  const est = vectors(data.trajectory);
  const gt = vectors(data.ground_truth);
  const landmarks = vectors(data.landmarks);
  const box = new THREE.Box3().setFromPoints(est.length ? est.concat(gt) : (gt.length ? gt : landmarks));
  if (box.isEmpty()) box.set(new THREE.Vector3(-1, -1, -1), new THREE.Vector3(1, 1, 1));
  const radius = lineRadius(box);

  const groups = {};
  const add = (name, object) => { if (object) { view.scene.add(object); groups[name] = object; } };
  add('truth', tube(gt, radius * 0.6, COLOR.truth, 10));
  add('estimate', tube(est, radius, COLOR.estimate, 11));
  if (est.length) add('start', marker(est[0], radius * 2.5, COLOR.start));
  if (landmarks.length) add('landmarks', pointCloud(landmarks, COLOR.landmarks));
  add('ellipsoids', ellipsoidMesh(Array.isArray(data.ellipsoids) ? data.ellipsoids : []));
  if (groups.ellipsoids) groups.ellipsoids.visible = false;
  const counts = { trajectory: est.length, ground_truth: gt.length, landmarks: landmarks.length,
    ellipsoids: groups.ellipsoids ? groups.ellipsoids.count : 0 };
  return { groups, box, counts };
}

/** The legend with a checkbox per layer (toggling groups[name].visible; data-gvio-toggle = name). */
function legend(container, view, groups, counts, map) {
  const toggle = (names) => (on) => {
    for (const name of names) if (groups[name]) groups[name].visible = on;
    view.invalidate();
  };
  const layer = (name, text, color, checked, dot, also = []) =>
    ({ id: name, text, color, checked, dot, toggle: toggle([name, ...also]) });
  overlay(container, [
    counts.trajectory && layer('estimate', 'estimate (' + counts.trajectory + ' poses)', COLOR.estimate, true, false, ['start']),
    counts.ground_truth && layer('truth', 'ground truth', COLOR.truth, true),
    counts.landmarks && layer('landmarks', 'landmarks (' + counts.landmarks + ')', COLOR.landmarks, true, true),
    map && layer('map', 'Gaussian map (' + (map.count ?? '?') + ' of ' + (map.total ?? '?') + ')', '#bdbdbd', true, true),
    counts.ellipsoids && layer('ellipsoids', '3-sigma ellipsoids (' + counts.ellipsoids + ')', COLOR.ellipsoids, false),
  ].filter(Boolean));
}

export async function draw3d(container, data, options = {}) {
  const onError = options.onError || ((where, err) => console.error(where, err));
  const view = createView(container);
  const status = statusLine(container);
  status.textContent = 'drag: orbit \u00b7 right-drag: pan \u00b7 wheel: zoom';
  const stats = { frames: 0, splats: { count: 0, total: 0, sorted: 0, rendered: false, error: null } };
  window.GVIO_VIEW3D_STATS = stats;
  const splatFailed = (err) => {
    stats.splats.error = String(err && err.message ? err.message : err);
    onError('3D view: Gaussian splats', err);
    status.textContent = 'Gaussian map not shown: ' + stats.splats.error;
  };

  const { groups, box, counts } = buildScene(view, data);
  Object.assign(stats, counts);
  const map = data.map && data.map.base64 ? data.map : null;
  let bytes = null;
  try {
    bytes = map ? splatBytes(map) : null;
  } catch (err) {
    splatFailed(err);
  }
  frameCamera(view, box, bytes ? splatCentroid(bytes) : null);
  legend(container, view, groups, counts, map);

  await view.nextFrame(); // the lines, before the (slower) splats
  stats.lines_ms = Math.round(performance.now());
  if (bytes) {
    try {
      groups.map = await addSplats(view, bytes);
      const sv = view.splatViewer;
      Object.assign(stats.splats, { count: sv.splatMesh.getSplatCount(), total: map.total ?? null,
        sorted: sv.lastSplatSortCount, rendered: sv.lastSplatSortCount > 0 });
      if (!stats.splats.rendered) status.textContent += ' \u00b7 no splats in view';
    } catch (err) {
      splatFailed(err);
    }
  }
  await view.nextFrame();
  stats.done_ms = Math.round(performance.now());
  stats.frames = view.frames;
  return { canvas: view.renderer.domElement, stats };
}
