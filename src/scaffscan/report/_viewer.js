// scaffscan report: the 3D view. Reads the JSON in #scaffscan-data, draws the as-built model
// (one mesh, coloured per component status), the downsampled cloud (coloured per point status),
// the bay outlines and a marker per place; a click on a row with data-place flies there.
(function () {
  "use strict";
  var t0 = performance.now();
  var D = JSON.parse(document.getElementById("scaffscan-data").textContent);
  var COL = {0: [0.62, 0.64, 0.67], 1: [0.18, 0.62, 0.27], 2: [0.94, 0.46, 0.0],
             3: [0.88, 0.12, 0.12], 4: [0.44, 0.28, 0.91]};
  var CODE = {ok: 1, finding: 2, missing: 3, not_observed: 4, safe: 1, unsafe: 3};
  function bytes(b64) {
    if (Uint8Array.fromBase64) return Uint8Array.fromBase64(b64).buffer;
    var s = atob(b64), u = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
    return u.buffer;
  }
  var view = document.getElementById("view");
  var state = {ready: false, flights: 0, flying: false, ms: {parse: performance.now() - t0}};
  window.scaffscanView = state;
  var canvasTest = document.createElement("canvas");
  if (!(canvasTest.getContext("webgl2") || canvasTest.getContext("webgl"))) {
    view.textContent = "This browser cannot show the 3D view (no WebGL); the tables above hold the findings.";
    state.ready = true; state.webgl = false;
    return;
  }
  var w = view.clientWidth || 800, h = view.clientHeight || 500;
  var renderer = new THREE.WebGLRenderer({antialias: false, preserveDrawingBuffer: true});
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setSize(w, h);
  view.appendChild(renderer.domElement);
  var scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  var camera = new THREE.PerspectiveCamera(50, w / h, 0.05, 5000);
  camera.up.set(0, 0, 1);
  var controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;

  state.ms.setup = performance.now() - t0;
  var box = new THREE.Box3(), modelBox = new THREE.Box3();
  if (D.mesh) {
    var pos = new Float32Array(bytes(D.mesh.position));
    var comp = new Int32Array(bytes(D.mesh.component));
    var idx = new Uint32Array(bytes(D.mesh.index));
    var colour = new Float32Array(pos.length);
    for (var i = 0; i < comp.length; i++) {
      var c = COL[comp[i] >= 0 ? D.component_status[comp[i]] : 0];
      colour[3 * i] = c[0]; colour[3 * i + 1] = c[1]; colour[3 * i + 2] = c[2];
    }
    var g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(pos, 3));
    g.setAttribute("color", new THREE.BufferAttribute(colour, 3));
    g.setIndex(new THREE.BufferAttribute(idx, 1));
    g.computeVertexNormals();
    // light baked into the colours (one unlit shader program compiles faster than a lit one)
    var nrm = g.getAttribute("normal").array, L = [0.35, -0.55, 0.76];
    for (var v = 0; v < comp.length; v++) {
      var lit = 0.62 + 0.38 * Math.abs(nrm[3 * v] * L[0] + nrm[3 * v + 1] * L[1] + nrm[3 * v + 2] * L[2]);
      colour[3 * v] *= lit; colour[3 * v + 1] *= lit; colour[3 * v + 2] *= lit;
    }
    g.getAttribute("color").needsUpdate = true;
    var mesh = new THREE.Mesh(g, new THREE.MeshBasicMaterial({vertexColors: true, side: THREE.DoubleSide}));
    scene.add(mesh);
    g.computeBoundingBox();
    modelBox.union(g.boundingBox);
  }
  state.ms.mesh = performance.now() - t0;
  if (D.cloud) {
    var cp = new Float32Array(bytes(D.cloud.position));
    var cs = new Uint8Array(bytes(D.cloud.status));
    var cc = new Float32Array(cp.length);
    for (var j = 0; j < cs.length; j++) {
      var k = COL[cs[j]] || COL[0];
      cc[3 * j] = k[0]; cc[3 * j + 1] = k[1]; cc[3 * j + 2] = k[2];
    }
    var pg = new THREE.BufferGeometry();
    pg.setAttribute("position", new THREE.BufferAttribute(cp, 3));
    pg.setAttribute("color", new THREE.BufferAttribute(cc, 3));
    var cloud = new THREE.Points(pg, new THREE.PointsMaterial({size: 2, sizeAttenuation: false, vertexColors: true}));
    scene.add(cloud);
    pg.computeBoundingBox();
    box.union(pg.boundingBox);
  }
  state.ms.cloud = performance.now() - t0;
  var lines = [], lineCol = [];
  (D.bays || []).forEach(function (b) {
    var c = COL[CODE[b.status] || 0];
    for (var q = 0; q < b.corners.length; q++) {
      var a = b.corners[q], e = b.corners[(q + 1) % b.corners.length];
      lines.push(a[0], a[1], a[2], e[0], e[1], e[2]);
      lineCol.push(c[0], c[1], c[2], c[0], c[1], c[2]);
    }
  });
  if (lines.length) {
    var lg = new THREE.BufferGeometry();
    lg.setAttribute("position", new THREE.Float32BufferAttribute(lines, 3));
    lg.setAttribute("color", new THREE.Float32BufferAttribute(lineCol, 3));
    scene.add(new THREE.LineSegments(lg, new THREE.LineBasicMaterial({vertexColors: true})));
  }
  var ball = new THREE.SphereGeometry(0.12, 16, 12);
  (D.places || []).forEach(function (p) {
    var m = new THREE.Mesh(ball, new THREE.MeshBasicMaterial({color: new THREE.Color().fromArray(COL[CODE[p.status] || 2])}));
    m.position.fromArray(p.location);
    scene.add(m);
    modelBox.expandByPoint(m.position);
  });
  if (!modelBox.isEmpty()) box = modelBox;
  if (box.isEmpty()) box.set(new THREE.Vector3(-1, -1, -1), new THREE.Vector3(1, 1, 1));
  var centre = box.getCenter(new THREE.Vector3());
  var radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 1);
  camera.position.copy(centre).add(new THREE.Vector3(0.6, -1.6, 0.8).normalize().multiplyScalar(radius * 2.2));
  controls.target.copy(centre);
  camera.far = radius * 50;
  camera.updateProjectionMatrix();
  controls.update();

  var flight = null;
  function flyTo(location) {
    var target = new THREE.Vector3().fromArray(location);
    var dir = camera.position.clone().sub(controls.target);
    if (dir.lengthSq() < 1e-9) dir.set(0.6, -1.6, 0.8);
    dir.normalize().multiplyScalar(Math.min(4, radius * 2));
    flight = {t0: performance.now(), ms: 700,
              fromPos: camera.position.clone(), fromTarget: controls.target.clone(),
              toPos: target.clone().add(dir), toTarget: target};
    state.flights += 1;
    state.flying = true;
    requestFrame();
  }
  state.flyTo = flyTo;
  state.camera = function () { return camera.position.toArray().concat(controls.target.toArray()); };
  document.querySelectorAll("[data-place]").forEach(function (row) {
    row.addEventListener("click", function () {
      var p = D.places[Number(row.getAttribute("data-place"))];
      if (!p) return;
      document.querySelectorAll(".picked").forEach(function (r) { r.classList.remove("picked"); });
      row.classList.add("picked");
      view.scrollIntoView({block: "center"});
      flyTo(p.location);
    });
  });
  window.addEventListener("resize", function () {
    var W = view.clientWidth || w, H = view.clientHeight || h;
    camera.aspect = W / H; camera.updateProjectionMatrix(); renderer.setSize(W, H);
    requestFrame();
  });
  // draw on demand: a frame when the view changes, frames while a flight lasts
  var pending = false;
  function requestFrame() {
    if (!pending) { pending = true; requestAnimationFrame(frame); }
  }
  controls.addEventListener("change", requestFrame);
  function frame(now) {
    pending = false;
    if (flight) {
      var s = Math.min((now - flight.t0) / flight.ms, 1), e = s * s * (3 - 2 * s);
      camera.position.lerpVectors(flight.fromPos, flight.toPos, e);
      controls.target.lerpVectors(flight.fromTarget, flight.toTarget, e);
      if (s >= 1) { flight = null; state.flying = false; } else requestFrame();
    }
    controls.update();
    renderer.render(scene, camera);
    state.frames = (state.frames || 0) + 1;
    if (state.frames === 1) {
      state.ms.first_frame = performance.now() - t0;
      state.ms.since_navigation = performance.now();  // page load to the first frame drawn
    }
    state.ready = true;
  }
  state.ms.build = performance.now() - t0;
  requestFrame();
})();
