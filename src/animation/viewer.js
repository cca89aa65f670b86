// deltafmu animate: the page's viewer. SCENE (SI units) comes from src/animation/mod.rs; the
// scene is drawn in millimetres, Z up, the world frame of docs/method.md §2.
(function () {
  "use strict";
  const S = SCENE, F = S.frames, G = S.geometry, N = F.t.length;
  const MM = 1000;
  const el = (id) => document.getElementById(id);
  const v3 = (p) => new THREE.Vector3(p[0] * MM, p[1] * MM, p[2] * MM);
  const deg = (r) => (r * 180 / Math.PI).toFixed(2);
  const mm = (m) => (m * MM).toFixed(3);

  // ---- state: frame, magnification, playback ------------------------------------------------
  function parseHash() {
    const out = {};
    for (const kv of location.hash.replace(/^#/, "").split("&")) {
      const [k, v] = kv.split("=");
      if (k && v !== undefined && isFinite(parseFloat(v))) out[k] = parseFloat(v);
    }
    return out;
  }
  function frameAt(t) {
    // the last frame with F.t[k] <= t (binary search), clamped
    let lo = 0, hi = N - 1;
    if (t <= F.t[0]) return 0;
    if (t >= F.t[hi]) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (F.t[mid] <= t) lo = mid; else hi = mid;
    }
    // nearest of the two
    return (t - F.t[lo] <= F.t[hi] - t) ? lo : hi;
  }
  const hash = parseHash();
  let mag = hash.mag !== undefined ? hash.mag : 100;
  let frame = hash.t !== undefined ? frameAt(hash.t) : 0;
  let playing = hash.t === undefined;
  let simTime = F.t[frame];
  let speed = 1;

  // ---- renderer, camera, controls ----------------------------------------------------------
  const view = el("view");
  // #w=..&h=.. fixes the canvas size (CSS px, at the top left) whatever the window: tests use it.
  const fixed = hash.w > 0 && hash.h > 0;
  const width = () => (fixed ? hash.w : window.innerWidth);
  const height = () => (fixed ? hash.h : window.innerHeight);
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(width(), height());
  renderer.setClearColor(0xf4f5f7);
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(35, width() / height(), 1, 20000);
  camera.up.set(0, 0, 1);
  // Looking at the working volume from +X (the gate path lies in the YZ plane), a little above.
  const reach = G.R + G.L1 + G.L2;
  const target = new THREE.Vector3(0, 0, -0.4 * reach * MM);
  camera.position.set(2.1 * reach * MM, 0.75 * reach * MM, 0.2 * reach * MM);
  camera.lookAt(target);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(target);
  controls.update();

  scene.add(new THREE.HemisphereLight(0xffffff, 0x8890a0, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(600, 300, 900);
  scene.add(sun);

  // ---- helpers ----------------------------------------------------------------------------
  const Y = new THREE.Vector3(0, 1, 0);
  function cylinder(radius, color) {
    const m = new THREE.Mesh(new THREE.CylinderGeometry(1, 1, 1, 16),
      new THREE.MeshLambertMaterial({ color }));
    m.userData.radius = radius;
    scene.add(m);
    return m;
  }
  function place(mesh, a, b) {
    const d = new THREE.Vector3().subVectors(b, a);
    const len = d.length();
    mesh.position.copy(a).addScaledVector(d, 0.5);
    if (len > 1e-9) mesh.quaternion.setFromUnitVectors(Y, d.clone().divideScalar(len));
    mesh.scale.set(mesh.userData.radius, Math.max(len, 1e-6), mesh.userData.radius);
  }
  function sphere(radius, color, p) {
    const m = new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 12),
      new THREE.MeshLambertMaterial({ color }));
    if (p) m.position.copy(p);
    scene.add(m);
    return m;
  }
  function line(points, color) {
    const geo = new THREE.BufferGeometry();
    geo.setAttribute("position", new THREE.BufferAttribute(new Float32Array(points.length * 3), 3));
    const l = new THREE.Line(geo, new THREE.LineBasicMaterial({ color }));
    setLine(l, points);
    scene.add(l);
    return l;
  }
  function setLine(l, points) {
    const a = l.geometry.attributes.position;
    points.forEach((p, i) => a.setXYZ(i, p.x, p.y, p.z));
    a.needsUpdate = true;
    l.geometry.computeBoundingSphere();
  }

  // ---- the fixed parts: base, motors, nodes, grid --------------------------------------------
  const w = G.rod_width * MM, R = G.R * MM, r = G.r * MM, D = G.D * MM, d = G.d * MM;
  const arms = S.arms.map((a) => ({
    dir: v3(a.dir).divideScalar(MM), axis: v3(a.axis).divideScalar(MM), motor: v3(a.motor),
  }));
  const basePlate = new THREE.Mesh(new THREE.CylinderGeometry(1.35 * R, 1.35 * R, 6, 6),
    new THREE.MeshLambertMaterial({ color: 0x9aa3ad }));
  basePlate.rotation.x = Math.PI / 2;
  basePlate.rotation.y = Math.PI / 6;
  basePlate.position.set(0, 0, 3);
  scene.add(basePlate);
  for (const a of arms) {
    const motor = cylinder(Math.max(0.15 * R, 6), 0x3b4754);
    const half = a.axis.clone().multiplyScalar(Math.max(0.25 * R, 10));
    place(motor, a.motor.clone().sub(half), a.motor.clone().add(half));
    const bracket = cylinder(Math.max(0.04 * R, 2), 0x6b7580);
    place(bracket, a.dir.clone().multiplyScalar(R), a.motor);
  }
  const nodeLabels = [];
  for (const n of S.nodes) {
    const p = v3(n.p);
    sphere(3, 0x7b3fb0, p);
    const div = document.createElement("div");
    div.className = "node";
    div.textContent = n.name;
    el("labels").appendChild(div);
    nodeLabels.push({ p, div });
  }
  let zmin = Infinity;
  for (const p of F.tool) zmin = Math.min(zmin, p[2] * MM);
  for (const n of S.nodes) zmin = Math.min(zmin, n.p[2] * MM);
  const grid = new THREE.GridHelper(500, 20, 0xb0b6bf, 0xd5d9de);
  grid.rotation.x = Math.PI / 2;
  grid.position.set(0, 0, zmin - 40);
  scene.add(grid);
  scene.add(new THREE.AxesHelper(50));

  // ---- the moving parts ----------------------------------------------------------------------
  const upper = arms.map(() => cylinder(Math.max(0.06 * R, 3), 0xe08a1e));
  const elbowBar = arms.map(() => cylinder(Math.max(0.025 * R, 2), 0x555555));
  const rods = [];
  for (let i = 0; i < 6; i++) rods.push(cylinder(Math.max(0.02 * R, 1.5), 0xb8b8b8));
  const platformShape = new THREE.Shape();
  arms.forEach((a, i) => {
    for (const s of [-1, 1]) {
      const p = a.dir.clone().multiplyScalar(r).addScaledVector(a.axis, s * w / 2);
      if (i === 0 && s === -1) platformShape.moveTo(p.x, p.y); else platformShape.lineTo(p.x, p.y);
    }
  });
  const platform = new THREE.Mesh(new THREE.ExtrudeGeometry(platformShape, { depth: 5, bevelEnabled: false }),
    new THREE.MeshLambertMaterial({ color: 0x4f86c6 }));
  scene.add(platform);
  const tool = cylinder(Math.max(0.1 * r, 4), 0x2d2d2d);
  const toolTip = sphere(Math.max(0.1 * r, 4) * 1.2, 0xd62424);
  const payload = new THREE.Mesh(new THREE.BoxGeometry(30, 30, 16),
    new THREE.MeshLambertMaterial({ color: 0x2e9e5b }));
  scene.add(payload);

  // ---- trails ------------------------------------------------------------------------------
  const cmdLine = F.cmd ? line(F.cmd.map(v3), 0x2e9e5b) : null;
  const simPoints = () => F.fk.map((fk, k) => drawnTool(k));
  const simLine = line(simPoints(), 0xd62424);

  // ---- rod colours ---------------------------------------------------------------------------
  let fmin = Infinity, fmax = -Infinity;
  if (F.rod) for (const f of F.rod) for (const x of f) { fmin = Math.min(fmin, x); fmax = Math.max(fmax, x); }
  const cLow = new THREE.Color(0x2457d6), cMid = new THREE.Color(0xb8b8b8), cHigh = new THREE.Color(0xd62424);
  function rodColor(f) {
    if (!F.rod || !(fmax > fmin)) return cMid;
    const u = (f - fmin) / (fmax - fmin);
    return u < 0.5 ? cLow.clone().lerp(cMid, 2 * u) : cMid.clone().lerp(cHigh, 2 * u - 1);
  }

  // ---- legend ------------------------------------------------------------------------------
  const legend = [
    `<b>${escapeHtml(S.title)}</b> (${escapeHtml(S.format)}), ${N} frames`,
    `<span class="sw" style="background:#2e9e5b"></span>commanded path ${F.cmd ? "(FK of commanded joints)" : "(not in this CSV)"}`,
    `<span class="sw" style="background:#d62424"></span>simulated tool path (deflection magnified)`,
    `<span style="color:#7b3fb0">&#9679;</span> Table 1 nodes R0-R4`,
    F.rod ? `rods: <span id="ramp"></span> ${fmin.toFixed(2)} .. ${fmax.toFixed(2)} N`
      : "rods: no rod forces in this CSV",
    `geometry (mm): R ${R.toFixed(1)}, r ${r.toFixed(1)}, L1 ${(G.L1 * MM).toFixed(1)}, L2 ${(G.L2 * MM).toFixed(1)}, D ${D.toFixed(1)}, d ${d.toFixed(1)}`,
    `three.js ${S.three_version} (MIT); drag to orbit, wheel to zoom`,
  ];
  el("legend").innerHTML = legend.join("<br>");
  function escapeHtml(s) {
    return String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[c]));
  }

  // ---- per frame -----------------------------------------------------------------------------
  function drawnTool(k) {
    // platform = FK(theta) + mag * (tool - FK(theta)), as deltafmu::animation::drawn_tool
    const fk = F.fk[k], t = F.tool[k];
    return new THREE.Vector3(
      (fk[0] + mag * (t[0] - fk[0])) * MM,
      (fk[1] + mag * (t[1] - fk[1])) * MM,
      (fk[2] + mag * (t[2] - fk[2])) * MM);
  }
  function pose(k) {
    const P = drawnTool(k);
    const O = P.clone().add(new THREE.Vector3(0, 0, d));
    arms.forEach((a, i) => {
      const B = v3(F.elbow[k][i]);
      place(upper[i], a.motor, B);
      place(elbowBar[i], B.clone().addScaledVector(a.axis, -w / 2), B.clone().addScaledVector(a.axis, w / 2));
      const C = O.clone().addScaledVector(a.dir, r);
      for (let j = 0; j < 2; j++) {
        const s = j === 0 ? 0.5 : -0.5; // rod + is w/2 along the motor axis
        const rod = rods[2 * i + j];
        place(rod, B.clone().addScaledVector(a.axis, s * w), C.clone().addScaledVector(a.axis, s * w));
        rod.material.color.copy(rodColor(F.rod ? F.rod[k][2 * i + j] : 0));
      }
    });
    platform.position.copy(O).add(new THREE.Vector3(0, 0, -2.5));
    place(tool, O, P);
    toolTip.position.copy(P);
    payload.visible = !!(F.magnet && F.magnet[k]);
    payload.position.copy(P).add(new THREE.Vector3(0, 0, -8 - toolTip.geometry.parameters.radius));
    simLine.geometry.setDrawRange(0, k + 1);
    return P;
  }
  function readout(k) {
    const rows = [];
    const th = F.theta[k];
    rows.push(`t        ${F.t[k].toFixed(3)} s   frame ${k + 1}/${N}`);
    rows.push(`segment  ${F.segment ? F.segment[k] : "-"}   magnet ${F.magnet ? (F.magnet[k] ? "on (payload)" : "off") : "-"}`);
    rows.push(`theta    ${deg(th[0])} ${deg(th[1])} ${deg(th[2])} deg`);
    const tp = F.tool[k];
    rows.push(`tool     ${mm(tp[0])} ${mm(tp[1])} ${mm(tp[2])} mm`);
    if (F.cmd) { const c = F.cmd[k]; rows.push(`command  ${mm(c[0])} ${mm(c[1])} ${mm(c[2])} mm`); }
    const dv = F.dev[k];
    rows.push(`deviat.  ${mm(dv[0])} ${mm(dv[1])} ${mm(dv[2])} mm  (drawn x${mag})`);
    if (F.tau) { const t = F.tau[k]; rows.push(`tau      ${t[0].toFixed(3)} ${t[1].toFixed(3)} ${t[2].toFixed(3)} N m`); }
    if (F.rod) rows.push(`rods     ${F.rod[k].map((f) => f.toFixed(2)).join(" ")} N`);
    el("readout").textContent = rows.join("\n");
    el("time").textContent = `t = ${F.t[k].toFixed(2)} s`;
  }
  function screen(p) {
    const q = p.clone().project(camera);
    const rect = renderer.domElement.getBoundingClientRect();
    return [rect.left + (q.x + 1) / 2 * rect.width, rect.top + (1 - q.y) / 2 * rect.height];
  }
  function render() {
    const P = pose(frame);
    renderer.render(scene, camera);
    for (const n of nodeLabels) {
      const [x, y] = screen(n.p);
      n.div.style.left = x + "px";
      n.div.style.top = y + "px";
    }
    readout(frame);
    el("slider").value = String(frame);
    el("probe").textContent = JSON.stringify({
      frame, t: F.t[frame], mag, playing,
      width: width(), height: height(),
      base: screen(new THREE.Vector3(0, 0, 0)),
      tool: screen(P),
      motors: arms.map((a) => screen(a.motor)),
      // points nothing moving ever covers: above the base on its axis, and the grid's near corner
      still: [screen(new THREE.Vector3(0, 0, 40)), screen(new THREE.Vector3(200, -200, grid.position.z))],
    });
  }

  // ---- controls ------------------------------------------------------------------------------
  const slider = el("slider");
  slider.max = String(N - 1);
  slider.addEventListener("input", () => { frame = +slider.value; simTime = F.t[frame]; render(); });
  const playBtn = el("play");
  function setPlaying(p) { playing = p; playBtn.textContent = p ? "Pause" : "Play"; if (p) last = null; }
  playBtn.addEventListener("click", () => {
    if (!playing && frame === N - 1) { frame = 0; simTime = F.t[0]; }
    setPlaying(!playing);
  });
  el("speed").addEventListener("change", (e) => { speed = +e.target.value; });
  const magSel = el("mag");
  if (![...magSel.options].some((o) => +o.value === mag)) {
    const o = document.createElement("option"); o.value = String(mag); o.textContent = "x" + mag; magSel.appendChild(o);
  }
  magSel.value = String(mag);
  magSel.addEventListener("change", (e) => { mag = +e.target.value; setLine(simLine, simPoints()); render(); });
  controls.addEventListener("change", render);
  window.addEventListener("resize", () => {
    camera.aspect = width() / height();
    camera.updateProjectionMatrix();
    renderer.setSize(width(), height());
    render();
  });
  window.addEventListener("hashchange", () => {
    const h = parseHash();
    if (h.mag !== undefined) { mag = h.mag; setLine(simLine, simPoints()); }
    if (h.t !== undefined) { frame = frameAt(h.t); simTime = F.t[frame]; setPlaying(false); }
    render();
  });
  let last = null;
  function tick(now) {
    if (playing) {
      if (last !== null) {
        simTime += (now - last) / 1000 * speed;
        if (simTime > F.t[N - 1]) simTime = F.t[0] + (simTime - F.t[N - 1]) % Math.max(F.t[N - 1] - F.t[0], 1e-9);
        frame = frameAt(simTime);
        render();
      }
      last = now;
    } else {
      last = null;
    }
    requestAnimationFrame(tick);
  }
  if (hash.ui === 0) for (const id of ["readout", "legend", "panel", "labels"]) el(id).style.display = "none";
  setPlaying(playing);
  render();
  if (!window.__deltafmuErrors.length) el("status").textContent = "ok";
  requestAnimationFrame(tick);
})();
