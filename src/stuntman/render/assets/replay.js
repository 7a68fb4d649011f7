// stuntman replay page: plays back a run record embedded in this file (see stuntman/render/replay.py).
// MuJoCo's world frame is used as is (z up); quaternions in the data are MuJoCo's (w, x, y, z).

const DATA = JSON.parse(document.getElementById("stuntman-data").textContent);
const MARK_GLYPHS = { push: "\u25B2", command: "\u25CF", success: "\u2605", failure: "\u2716", preempt: "\u25C6" };
const DECISION_GLYPH = "\u25BC";
const NO_CONTROLLER = "-";
const DECISIONS = DATA.decisions || [];
const CURVES = DATA.curves || {};
const CHARACTER_COLORS = DATA.character_colors || {};
const COM_AXES = [["x", "#7fb3e6"], ["y", "#f6b26b"], ["z", "#9ad08a"]];
// px inside each curve canvas: left and right as the bands' margins (half the slider thumb), so that a
// time has the same x on the slider, the bands and every plot
const PLOT_PAD = { left: 7, right: 7, top: 13, bottom: 4 };

function decode(entry) {
  const bytes = Uint8Array.from(atob(entry.b64), (c) => c.charCodeAt(0));
  return { array: new Float32Array(bytes.buffer), shape: entry.shape };
}

const frameTimes = decode(DATA.frame_times).array;
const poses = decode(DATA.poses);
const follow = decode(DATA.follow).array;
const nMoving = DATA.bodies.moving.length;
const duration = Math.max(DATA.duration, frameTimes[frameTimes.length - 1] || 0);

// ---------------------------------------------------------------- time -> frame, controller
function frameAt(t) {
  // index k of the last frame at or before t, and the fraction towards frame k + 1
  let lo = 0, hi = frameTimes.length - 1;
  if (t <= frameTimes[0]) return [0, 0];
  if (t >= frameTimes[hi]) return [hi, 0];
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (frameTimes[mid] <= t) lo = mid; else hi = mid;
  }
  const span = frameTimes[lo + 1] - frameTimes[lo];
  return [lo, span > 0 ? (t - frameTimes[lo]) / span : 0];
}

function controllerAt(character, t) {
  // the segment with the latest start at or before t (a new activation wins at its own time)
  let name = NO_CONTROLLER;
  for (const [start, , controller] of DATA.segments[character] || []) {
    if (start <= t + 1e-9) name = controller; else break;
  }
  return name;
}

// ---------------------------------------------------------------- UI (works without WebGL)
const els = {
  play: document.getElementById("play"), speed: document.getElementById("speed"),
  slider: document.getElementById("timeline"), time: document.getElementById("time"),
  captions: document.getElementById("captions"), tracks: document.getElementById("tracks"),
  legend: document.getElementById("legend"), message: document.getElementById("message"),
  info: document.getElementById("info"),
};
els.slider.max = String(duration);
els.slider.step = "0.01";
els.info.textContent = [DATA.scenario, DATA.seed !== null && DATA.seed !== undefined ? `seed ${DATA.seed}` : "",
  DATA.status, DATA.run_dir].filter(Boolean).join(" \u00b7 ") + " \u00b7 drag to orbit, wheel to zoom, space to play";

const captionEls = {};
const swatchEls = {};
const decisionMarks = {};

function lighten(hex, amount = 0.4) {
  // a character colour made legible as text on the dark panels: mixed this far towards white
  const v = parseInt(hex.slice(1), 16);
  const mix = (c) => Math.round(c + amount * (255 - c));
  return `rgb(${mix((v >> 16) & 255)}, ${mix((v >> 8) & 255)}, ${mix(v & 255)})`;
}
for (const c of DATA.characters) {
  const row = document.createElement("div");
  const swatch = document.createElement("span");
  swatch.className = "swatch";
  const label = document.createElement("span");
  label.textContent = `${c}: `;
  label.style.color = lighten(CHARACTER_COLORS[c] || "#e8e8e8");
  const name = document.createElement("span");
  name.id = `controller-${c}`;
  name.textContent = NO_CONTROLLER;
  row.append(swatch, label, name);
  els.captions.append(row);
  captionEls[c] = name;
  swatchEls[c] = swatch;

  const trackRow = document.createElement("div");
  trackRow.className = "track-row";
  const trackLabel = document.createElement("div");
  trackLabel.className = "track-label";
  trackLabel.textContent = c;
  trackLabel.style.color = lighten(CHARACTER_COLORS[c] || "#e8e8e8");
  const area = document.createElement("div");
  area.className = "track-area";
  const band = document.createElement("div");
  band.className = "band";
  band.id = `band-${c}`;
  for (const [start, end, controller] of DATA.segments[c]) {
    const seg = document.createElement("div");
    seg.className = "segment";
    seg.dataset.controller = controller;
    seg.style.left = `${(100 * start) / duration}%`;
    seg.style.width = `${(100 * Math.max(end - start, 0)) / duration}%`;
    seg.style.background = DATA.colors[controller] || "#999";
    seg.textContent = controller;
    seg.title = `${controller}: ${start.toFixed(2)} s to ${end.toFixed(2)} s`;
    band.append(seg);
  }
  for (const e of DATA.events.filter((ev) => ev.character === c)) {
    const mark = document.createElement("span");
    mark.className = `mark mark-${e.event}`;
    mark.dataset.event = e.event;
    mark.dataset.t = String(e.t);
    mark.textContent = MARK_GLYPHS[e.event] || "\u2022";
    mark.style.left = `${(100 * e.t) / duration}%`;
    mark.title = `${e.t.toFixed(2)} s  ${e.event}${e.controller ? " " + e.controller : ""}: ${e.reason}`;
    mark.addEventListener("click", (ev) => { ev.stopPropagation(); seek(e.t); });
    band.append(mark);
  }
  DECISIONS.forEach((e, index) => {
    if (e.character !== c) return;
    const mark = document.createElement("span");
    mark.className = "mark mark-decision";
    mark.dataset.event = "decision";
    mark.dataset.index = String(index);
    mark.dataset.t = String(e.t);
    mark.textContent = DECISION_GLYPH;
    mark.style.left = `${(100 * e.t) / duration}%`;
    mark.title = `${e.t.toFixed(2)} s  chose ${e.controller}: ${e.reason} (click: explain)`;
    mark.addEventListener("click", (ev) => { ev.stopPropagation(); openExplain(index); });
    decisionMarks[index] = mark;
    band.append(mark);
  });
  band.addEventListener("click", (ev) => {
    const r = band.getBoundingClientRect();
    seek((duration * (ev.clientX - r.left)) / Math.max(r.width, 1));
    rememberTime();
  });
  area.append(band);
  trackRow.append(trackLabel, area);
  els.tracks.append(trackRow);
}
for (const [kind, glyph] of Object.entries(MARK_GLYPHS)) {
  if (!DATA.events.some((e) => e.event === kind)) continue;
  const item = document.createElement("span");
  const g = document.createElement("span");
  g.className = `mark-${kind}`;
  g.textContent = glyph;
  item.append(g, ` ${kind}`);
  els.legend.append(item);
}
if (DECISIONS.length) {
  const item = document.createElement("span");
  const g = document.createElement("span");
  g.className = "mark-decision";
  g.textContent = DECISION_GLYPH;
  item.append(g, " decision (click: explain)");
  els.legend.append(item);
}

// ---------------------------------------------------------------- explain panel (text from `stuntman explain`)
const explainEls = { box: document.getElementById("explain"), title: document.getElementById("explain-title"),
  text: document.getElementById("explain-text"), close: document.getElementById("explain-close") };
let explained = null;

function openExplain(index) {
  const e = DECISIONS[index];
  if (!e) return null;
  if (explained !== null && decisionMarks[explained]) decisionMarks[explained].classList.remove("selected");
  explained = index;
  if (decisionMarks[index]) decisionMarks[index].classList.add("selected");
  explainEls.title.textContent = `${e.character} at ${e.t.toFixed(2)} s: ${e.controller}`;
  explainEls.text.textContent = e.explain || `(no explanation recorded) ${e.reason}`;
  explainEls.box.classList.add("open");
  seek(e.t);
  return explainEls.text.textContent;
}

function closeExplain() {
  if (explained !== null && decisionMarks[explained]) decisionMarks[explained].classList.remove("selected");
  explained = null;
  explainEls.box.classList.remove("open");
}
explainEls.close.addEventListener("click", closeExplain);

// ---------------------------------------------------------------- score and COM curves under the view
const plots = []; // {canvas, cursor, readout, draw(), value(t)}
const curvesEl = document.getElementById("curves");

function decodeOr(entry) { return entry ? decode(entry) : null; }

function lastAtOrBefore(times, t) {
  let lo = 0, hi = times.length - 1;
  if (hi < 0 || t < times[0]) return -1;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (times[mid] <= t) lo = mid; else hi = mid; }
  return times[hi] <= t ? hi : lo;
}

function makePlot(parent, title, series, yLabel, readoutOf) {
  // series: [{name, color, times (Float32Array), values (Float32Array), step}]
  const wrap = document.createElement("div");
  wrap.className = "plot";
  const canvas = document.createElement("canvas");
  const cursor = document.createElement("div");
  cursor.className = "plot-cursor";
  const readout = document.createElement("div");
  readout.className = "plot-readout";
  wrap.append(canvas, cursor, readout);
  parent.append(wrap);
  let yMin = Infinity, yMax = -Infinity;
  for (const s of series) for (const v of s.values) { if (v < yMin) yMin = v; if (v > yMax) yMax = v; }
  if (!(yMax > yMin)) { yMin = (isFinite(yMin) ? yMin : 0) - 0.5; yMax = yMin + 1; }
  const span = yMax - yMin;
  yMin -= 0.05 * span; yMax += 0.05 * span;
  const plot = { wrap, canvas, cursor, readout, series, title };
  plot.xOf = (t, w) => PLOT_PAD.left + (w - PLOT_PAD.left - PLOT_PAD.right) * (t / Math.max(duration, 1e-9));
  plot.tOf = (x, w) => duration * (x - PLOT_PAD.left) / Math.max(w - PLOT_PAD.left - PLOT_PAD.right, 1);
  plot.draw = () => {
    const w = Math.max(wrap.clientWidth, 1), h = Math.max(wrap.clientHeight, 1);
    const ratio = window.devicePixelRatio || 1;
    canvas.width = Math.round(w * ratio); canvas.height = Math.round(h * ratio);
    const ctx = canvas.getContext("2d");
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.clearRect(0, 0, w, h);
    const yOf = (v) => PLOT_PAD.top + (h - PLOT_PAD.top - PLOT_PAD.bottom) * (1 - (v - yMin) / (yMax - yMin));
    ctx.strokeStyle = "#3a4048"; ctx.lineWidth = 1;
    ctx.strokeRect(PLOT_PAD.left + 0.5, PLOT_PAD.top + 0.5, w - PLOT_PAD.left - PLOT_PAD.right - 1,
                   h - PLOT_PAD.top - PLOT_PAD.bottom - 1);
    ctx.font = "10px system-ui, sans-serif";
    let x = PLOT_PAD.left + 3;
    const spans = typeof title === "string" ? [[title, "#aaa"]] : title;
    const range = `  [${yLabel}]  ${yMin.toFixed(span >= 5 ? 0 : 2)} .. ${yMax.toFixed(span >= 5 ? 0 : 2)}`;
    for (const [text, color] of [...spans, [range, "#aaa"]]) {
      ctx.fillStyle = color;
      ctx.fillText(text, x, 10);
      x += ctx.measureText(text).width;
    }
    for (const s of series) {
      ctx.strokeStyle = s.color; ctx.lineWidth = 1.4; ctx.beginPath();
      for (let i = 0; i < s.times.length; i++) {
        const x = plot.xOf(s.times[i], w), y = yOf(s.values[i]);
        if (i === 0) ctx.moveTo(x, y);
        else if (s.step) { ctx.lineTo(x, yOf(s.values[i - 1])); ctx.lineTo(x, y); }
        else ctx.lineTo(x, y);
      }
      ctx.stroke();
    }
  };
  plot.update = (t) => {
    const w = Math.max(wrap.clientWidth, 1);
    cursor.style.left = `${plot.xOf(t, w)}px`;
    readout.textContent = readoutOf(t);
  };
  let dragging = false;
  const scrub = (ev) => { const r = wrap.getBoundingClientRect(); seek(plot.tOf(ev.clientX - r.left, r.width)); };
  wrap.addEventListener("pointerdown", (ev) => { dragging = true; wrap.setPointerCapture(ev.pointerId); scrub(ev); });
  wrap.addEventListener("pointermove", (ev) => { if (dragging) scrub(ev); });
  wrap.addEventListener("pointerup", () => { dragging = false; rememberTime(); });
  plots.push(plot);
  return plot;
}

function column(matrix, k) {
  const [n, m] = matrix.shape;
  const out = new Float32Array(n);
  for (let i = 0; i < n; i++) out[i] = matrix.array[i * m + k];
  return out;
}

const curveReadouts = {};
for (const c of DATA.characters) {
  const cv = CURVES[c];
  if (!cv || (!cv.scores && !cv.com)) continue;
  const row = document.createElement("div");
  row.className = "curve-row";
  row.id = `curves-${c}`;
  const label = document.createElement("div");
  label.className = "track-label";
  label.textContent = c;
  label.style.color = lighten(CHARACTER_COLORS[c] || "#e8e8e8");
  row.append(label);
  curvesEl.append(row);
  curveReadouts[c] = {};
  const stack = document.createElement("div");
  stack.className = "curve-stack";
  row.append(stack);
  if (cv.scores) {
    const st = decode(cv.score_time).array, sc = decode(cv.scores);
    const series = cv.controllers.map((name, k) => ({ name, color: DATA.colors[name] || "#999", times: st,
      values: column(sc, k), step: true }));
    const readout = (t) => {
      const i = lastAtOrBefore(st, t);
      if (i < 0) return "";
      const ranked = series.map((s) => [s.name, s.values[i]]).sort((a, b) => b[1] - a[1]).slice(0, 3);
      return ranked.map(([n, v]) => `${n} ${Math.round(v)}`).join(" \u00b7 ");
    };
    const plot = makePlot(stack, "controller scores", series, "score", readout);
    plot.wrap.id = `plot-scores-${c}`;
    curveReadouts[c].scores = readout;
  }
  if (cv.com) {
    const ct = decode(cv.com_time).array, com = decode(cv.com);
    const series = [];
    COM_AXES.forEach(([axis, color], k) => {
      const values = column(com, k);
      if (axis === "y" && values.every((v) => Math.abs(v) < 1e-9)) return; // a planar character
      series.push({ name: axis, color, times: ct, values, step: false });
    });
    const readout = (t) => {
      const [k] = [Math.max(lastAtOrBefore(ct, t), 0)];
      return "COM " + series.map((s) => `${s.name} ${s.values[k].toFixed(2)}`).join(" ") + " m";
    };
    const title = [["centre of mass ", "#aaa"]];
    series.forEach((s, i) => title.push([s.name, s.color], [i < series.length - 1 ? ", " : "", "#aaa"]));
    const plot = makePlot(stack, title, series, "m", readout);
    plot.wrap.id = `plot-com-${c}`;
    curveReadouts[c].com = readout;
  }
}

function drawPlots() { for (const p of plots) p.draw(); }

// ---------------------------------------------------------------- 3D scene (three.js, inlined)
let THREE = null, renderer = null, scene = null, camera = null, controls = null, sun = null;
const bodyGroups = [];
let webgl = false;

async function loadThree() {
  const source = document.getElementById("three-source").textContent;
  const url = URL.createObjectURL(new Blob([source], { type: "text/javascript" }));
  try {
    return await import(url);
  } finally {
    URL.revokeObjectURL(url);
  }
}

function srgb(hex) {
  return new THREE.Color(hex); // hex strings are sRGB; three converts to its linear working space
}

function checkerTexture(geom) {
  const canvas = document.createElement("canvas");
  canvas.width = canvas.height = 2;
  const ctx = canvas.getContext("2d");
  const [a, b] = geom.checker.colors;
  ctx.fillStyle = a; ctx.fillRect(0, 0, 1, 1); ctx.fillRect(1, 1, 1, 1);
  ctx.fillStyle = b; ctx.fillRect(1, 0, 1, 1); ctx.fillRect(0, 1, 1, 1);
  const tex = new THREE.CanvasTexture(canvas);
  tex.colorSpace = THREE.SRGBColorSpace;
  tex.wrapS = tex.wrapT = THREE.RepeatWrapping;
  tex.magFilter = THREE.NearestFilter;
  tex.minFilter = THREE.LinearMipmapLinearFilter;
  tex.anisotropy = renderer.capabilities.getMaxAnisotropy();
  const cell = Math.max(geom.checker.cell, 1e-3);
  tex.repeat.set(geom.size[0] / cell, geom.size[1] / cell); // one texture = 2 x 2 cells
  return tex;
}

let skyDome = null;
const SKY_DOME_RADIUS = 150; // inside the camera's far plane

function makeSkyDome() {
  // the video's sky (MuJoCo's gradient skybox): sRGB colour linear in the view direction's height z,
  // SKY_TOP at the zenith, SKY_HORIZON at the horizon; a sphere around the camera, drawn behind everything
  const rgb = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16) / 255);
  const top = rgb(DATA.sky.top), horizon = rgb(DATA.sky.horizon);
  const geometry = new THREE.SphereGeometry(1, 48, 32).rotateX(Math.PI / 2); // poles on the z axis
  const pos = geometry.attributes.position;
  const colors = new Float32Array(pos.count * 3), c = new THREE.Color();
  for (let i = 0; i < pos.count; i++) {
    const z = pos.getZ(i);
    const mix = [0, 1, 2].map((k) => Math.min(Math.max(horizon[k] + (top[k] - horizon[k]) * z, 0), 1));
    c.setRGB(mix[0], mix[1], mix[2], THREE.SRGBColorSpace);
    colors.set([c.r, c.g, c.b], 3 * i);
  }
  geometry.setAttribute("color", new THREE.BufferAttribute(colors, 3));
  const material = new THREE.MeshBasicMaterial({ vertexColors: true, side: THREE.BackSide, depthWrite: false,
    depthTest: false, fog: false });
  const dome = new THREE.Mesh(geometry, material);
  dome.name = "sky";
  dome.scale.setScalar(SKY_DOME_RADIUS);
  dome.renderOrder = -1;
  dome.frustumCulled = false;
  return dome;
}

const labelEls = {};
function buildLabels() {
  const box = document.getElementById("labels");
  for (const [c, j] of Object.entries(DATA.labels || {})) {
    const el = document.createElement("div");
    el.className = "char-label";
    el.id = `label-${c}`;
    el.textContent = c;
    el.style.background = CHARACTER_COLORS[c] || "#555";
    box.append(el);
    labelEls[c] = { el, body: j };
  }
}

function placeLabels() {
  if (!webgl) return;
  const canvas = renderer.domElement;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  const v = new THREE.Vector3();
  for (const { el, body } of Object.values(labelEls)) {
    bodyGroups[body].getWorldPosition(v);
    v.z += DATA.label_above_m;
    v.project(camera);
    const visible = v.z < 1 && Math.abs(v.x) <= 1 && Math.abs(v.y) <= 1;
    el.style.display = visible ? "block" : "none";
    el.style.left = `${((v.x + 1) / 2) * w}px`;
    el.style.top = `${((1 - v.y) / 2) * h}px`;
  }
}

function geometryOf(geom) {
  const s = geom.size;
  switch (geom.type) {
    case "plane": return new THREE.PlaneGeometry(2 * s[0], 2 * s[1]);
    case "sphere": return new THREE.SphereGeometry(s[0], 24, 16);
    case "capsule": return new THREE.CapsuleGeometry(s[0], 2 * s[1], 8, 16).rotateX(Math.PI / 2);
    case "cylinder": return new THREE.CylinderGeometry(s[0], s[0], 2 * s[1], 24).rotateX(Math.PI / 2);
    case "ellipsoid": return new THREE.SphereGeometry(1, 24, 16).scale(s[0], s[1], s[2]);
    default: return new THREE.BoxGeometry(2 * s[0], 2 * s[1], 2 * s[2]);
  }
}

function buildScene() {
  const canvas = document.getElementById("scene");
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (err) {
    renderer = null;
  }
  if (!renderer || !renderer.getContext()) {
    showMessage("WebGL is not available in this browser: the 3D view is off (the timeline still works).");
    return false;
  }
  renderer.shadowMap.enabled = true;
  renderer.shadowMap.type = THREE.PCFShadowMap;
  scene = new THREE.Scene();
  scene.background = new THREE.Color(DATA.sky.horizon);
  skyDome = makeSkyDome();
  scene.add(skyDome);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x50535a, 1.6));
  sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.castShadow = true;
  sun.shadow.mapSize.set(1024, 1024);
  Object.assign(sun.shadow.camera, { left: -3, right: 3, top: 3, bottom: -3, near: 0.1, far: 20 });
  scene.add(sun, sun.target);

  const groups = {};
  const groupOf = (body) => {
    if (!groups[body]) {
      const g = new THREE.Group();
      g.name = DATA.bodies.names[body] || `body ${body}`;
      const fixed = DATA.bodies.static[body];
      if (fixed) {
        g.position.set(fixed[0], fixed[1], fixed[2]);
        g.quaternion.set(fixed[4], fixed[5], fixed[6], fixed[3]);
      }
      scene.add(g);
      groups[body] = g;
    }
    return groups[body];
  };
  for (const geom of DATA.geoms) {
    const a = geom.rgba[3];
    const material = new THREE.MeshStandardMaterial({
      color: srgb(geom.color), roughness: 0.85, metalness: 0.0, transparent: a < 1, opacity: a,
    });
    if (geom.type === "plane" && geom.checker) {
      material.map = checkerTexture(geom);
      material.color = new THREE.Color(0xffffff);
    }
    const mesh = new THREE.Mesh(geometryOf(geom), material);
    mesh.name = geom.name;
    mesh.position.set(geom.pos[0], geom.pos[1], geom.pos[2]);
    mesh.quaternion.set(geom.quat[1], geom.quat[2], geom.quat[3], geom.quat[0]);
    mesh.castShadow = geom.type !== "plane";
    mesh.receiveShadow = true;
    groupOf(geom.body).add(mesh);
  }
  for (const body of DATA.bodies.moving) bodyGroups.push(groupOf(body));
  buildLabels();

  camera = new THREE.PerspectiveCamera(45, 1, 0.05, 200);
  camera.up.set(0, 0, 1);
  const az = (DATA.camera.azimuth_deg * Math.PI) / 180, el = (DATA.camera.elevation_deg * Math.PI) / 180;
  const dist = DATA.camera.distance;
  const target = new THREE.Vector3(follow[0], follow[1], follow[2]);
  // MuJoCo free camera: it looks along (cos el cos az, cos el sin az, sin el) at the look-at point
  const forward = new THREE.Vector3(Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el));
  camera.position.copy(target).addScaledVector(forward, -dist);
  controls = new THREE.OrbitControls(camera, canvas);
  controls.target.copy(target);
  controls.enableDamping = false;
  controls.addEventListener("change", () => render());
  controls.update();
  window.addEventListener("resize", () => { resize(); render(); drawPlots(); });
  resize();
  return true;
}

// Software WebGL (no GPU) can be too slow for full resolution: while playing, if frames keep taking
// longer than SLOW_FRAME_MS, halve the rendering resolution (down to MIN_PIXEL_RATIO).
const SLOW_FRAME_MS = 45, SLOW_FRAMES = 20, MIN_PIXEL_RATIO = 0.5;
let pixelRatio = window.devicePixelRatio || 1, slowFrames = 0;

function adaptResolution(frameMs) {
  slowFrames = frameMs > SLOW_FRAME_MS ? slowFrames + 1 : 0;
  if (slowFrames >= SLOW_FRAMES && pixelRatio > MIN_PIXEL_RATIO) {
    pixelRatio = Math.max(MIN_PIXEL_RATIO, pixelRatio / 2);
    slowFrames = 0;
    resize();
  }
}

function resize() {
  if (!renderer) return;
  const canvas = renderer.domElement;
  const w = Math.max(canvas.clientWidth, 1), h = Math.max(canvas.clientHeight, 1);
  renderer.setPixelRatio(pixelRatio);
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}

function showMessage(text) {
  els.message.textContent = text;
  els.message.style.display = "block";
}

function applyPose(t) {
  if (!webgl) return;
  const [k, f] = frameAt(t);
  const k1 = Math.min(k + 1, frameTimes.length - 1);
  const p = poses.array, stride = nMoving * 7;
  const q0 = new THREE.Quaternion(), q1 = new THREE.Quaternion();
  for (let j = 0; j < nMoving; j++) {
    const a = k * stride + j * 7, b = k1 * stride + j * 7;
    const g = bodyGroups[j];
    g.position.set(p[a] + f * (p[b] - p[a]), p[a + 1] + f * (p[b + 1] - p[a + 1]), p[a + 2] + f * (p[b + 2] - p[a + 2]));
    q0.set(p[a + 4], p[a + 5], p[a + 6], p[a + 3]);
    q1.set(p[b + 4], p[b + 5], p[b + 6], p[b + 3]);
    g.quaternion.slerpQuaternions(q0, q1, f);
  }
  // follow camera: move camera and orbit target by the change of the (smoothed) followed point
  const target = new THREE.Vector3(
    follow[3 * k] + f * (follow[3 * k1] - follow[3 * k]),
    follow[3 * k + 1] + f * (follow[3 * k1 + 1] - follow[3 * k + 1]),
    follow[3 * k + 2] + f * (follow[3 * k1 + 2] - follow[3 * k + 2]));
  const delta = target.clone().sub(controls.target);
  camera.position.add(delta);
  controls.target.copy(target);
  sun.position.set(target.x + 2.0, target.y - 1.5, target.z + 6.0);
  sun.target.position.copy(target);
}

function render() {
  if (!webgl) return;
  skyDome.position.copy(camera.position);
  renderer.render(scene, camera);
  placeLabels();
}

// ---------------------------------------------------------------- playback
let t = 0, playing = false, speed = 1, lastNow = null, ready = false;

function show(time) {
  t = Math.min(Math.max(Number(time) || 0, 0), duration);
  els.slider.value = String(t);
  els.time.textContent = t.toFixed(2);
  for (const c of DATA.characters) {
    const name = controllerAt(c, t);
    captionEls[c].textContent = name;
    swatchEls[c].style.background = DATA.colors[name] || "transparent";
  }
  for (const p of plots) p.update(t);
  applyPose(t);
  if (webgl) controls.update();
  render();
}

function seek(time) {
  show(time);
  return state();
}

function setPlaying(on) {
  playing = on;
  if (on && t >= duration) show(0);
  els.play.textContent = on ? "Pause" : "Play";
  lastNow = null;
  if (!on) rememberTime();
}

// ---------------------------------------------------------------- #t=SECONDS in the address
// The page opens at the time in its fragment (#t=12.5; #time=12.5 also works) and, when paused or
// scrubbed, writes the time shown back into it, so the address can be shared to show that moment.
function fragmentTime() {
  const m = /^#(?:t|time)=([0-9]*\.?[0-9]+)s?$/.exec(decodeURIComponent(window.location.hash || ""));
  return m ? Number(m[1]) : null;
}

function rememberTime() {
  if (!ready) return;
  const hash = `#t=${t.toFixed(2)}`;
  if (window.location.hash !== hash) history.replaceState(null, "", hash);
}

window.addEventListener("hashchange", () => {
  const at = fragmentTime();
  if (at !== null) show(at);
});

function state() {
  const controllers = {};
  for (const c of DATA.characters) controllers[c] = controllerAt(c, t);
  const curves = {};
  for (const [c, r] of Object.entries(curveReadouts)) curves[c] = { scores: r.scores ? r.scores(t) : null,
    com: r.com ? r.com(t) : null };
  const labels = {};
  for (const [c, { el }] of Object.entries(labelEls)) {
    labels[c] = { shown: el.style.display !== "none", left: parseFloat(el.style.left), top: parseFloat(el.style.top) };
  }
  return { t, playing, speed, duration, ready, webgl, pixelRatio, frame: frameAt(t)[0], frames: frameTimes.length,
    controllers, curves, labels, explained: explained === null ? null : { index: explained,
      text: explainEls.text.textContent } };
}

function loop(now) {
  if (playing) {
    if (lastNow !== null) {
      if (webgl) adaptResolution(now - lastNow);
      const next = t + ((now - lastNow) / 1000) * speed;
      if (next >= duration) { show(duration); setPlaying(false); } else show(next);
    }
    lastNow = now;
  }
  requestAnimationFrame(loop);
}

els.play.addEventListener("click", () => setPlaying(!playing));
els.speed.addEventListener("change", () => { speed = Number(els.speed.value) || 1; });
els.slider.addEventListener("input", () => show(els.slider.value));
els.slider.addEventListener("change", () => rememberTime());
document.addEventListener("keydown", (ev) => {
  if (ev.target && ev.target.tagName === "SELECT") return;
  if (ev.code === "Escape") closeExplain();
  else if (ev.code === "Space") { ev.preventDefault(); setPlaying(!playing); }
  else if (ev.code === "ArrowRight") show(t + 0.1);
  else if (ev.code === "ArrowLeft") show(t - 0.1);
});

window.stuntmanReplay = { seek, state, explain: openExplain, closeExplain, play: () => setPlaying(true),
  pause: () => setPlaying(false),
  setSpeed: (s) => { speed = Number(s); els.speed.value = String(s); } };

try {
  THREE = await loadThree();
  webgl = buildScene();
} catch (err) {
  webgl = false;
  showMessage(`3D view unavailable: ${err && err.message ? err.message : err}`);
}
drawPlots();
if (!webgl) window.addEventListener("resize", drawPlots);
show(fragmentTime() ?? 0);
ready = true;
document.body.dataset.ready = "true";
requestAnimationFrame(loop);
