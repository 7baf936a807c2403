// gaitlab's walk player: the plan and the simulation of a run drawn in 3D on a 2D canvas
// (own perspective projection, painter's algorithm), with the ground reactions, the centres
// of pressure, a timeline of the half steps and touchdowns, and an orbit camera.
//
// The data (see src/report/player_data.rs) is rapier's world: X forward, Y up, Z to the
// robot's right. Each frame holds the skeleton's nodes, the two foot boxes and the torso box;
// positions are integers in units of `pos_unit` metres, forces in units of `force_unit` N.
'use strict';
(function () {
  const root = document.getElementById('player');
  const dataEl = document.getElementById('player-data');
  if (!root || !dataEl) return;
  const D = JSON.parse(dataEl.textContent);

  // ---- colours (the legend is built from these) ----
  const STYLE = {
    simulation: {
      legs: ['#1d4f91', '#2b2d42', '#5b9bd5'], // right leg, pelvis, left leg
      torso: '#51677d',
      foot: ['#1d4f91', '#5b9bd5'],
      alpha: 1.0,
      arrow: '#1a9641',
      cop: '#d7191c',
      print: 'rgba(29,79,145,0.55)',
      label: 'simulation (rapier)',
    },
    plan: {
      // Drawn as a wireframe over the simulation: where the two agree the orange lines lie on
      // the blue body, where they differ they part.
      wire: true,
      legs: ['#e8590c', '#b34700', '#f59f00'],
      torso: '#e8590c',
      foot: ['#e8590c', '#f59f00'],
      alpha: 0.95,
      arrow: '#e8590c',
      cop: '#f08c00',
      print: 'rgba(232,89,12,0.7)',
      label: 'plan (model), orange wireframe',
    },
  };
  const LIGHT = norm([0.35, 0.85, 0.4]);

  // ---- data ----
  const NN = D.nodes;
  const NP = D.points;
  const RATE = D.rate;
  const motions = D.motions.map(function (m) {
    const p = new Float64Array(m.p.length);
    for (let i = 0; i < p.length; i++) p[i] = m.p[i] * D.pos_unit;
    const l = new Float64Array(m.l.length);
    for (let i = 0; i < l.length; i++) l[i] = m.l[i] * (i % 6 < 3 ? D.pos_unit : D.force_unit);
    return {
      key: m.key, label: m.label, frames: m.frames, p: p, l: l,
      phases: m.phases, touchdowns: m.touchdowns,
      style: STYLE[m.key] || STYLE.simulation, visible: true,
    };
  });
  const byKey = {};
  motions.forEach(function (m) { byKey[m.key] = m; });
  const duration = Math.max.apply(null, motions.map(function (m) { return (m.frames - 1) / RATE; }));
  const FOOT_R = NN, FOOT_L = NN + 8, TORSO = NN + 16;
  const BOX_FACES = [[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]];

  // Extent of the walk, for the ground.
  let xmin = Infinity, xmax = -Infinity, zmin = Infinity, zmax = -Infinity;
  motions.forEach(function (m) {
    for (let i = 0; i < m.p.length; i += 3) {
      xmin = Math.min(xmin, m.p[i]); xmax = Math.max(xmax, m.p[i]);
      zmin = Math.min(zmin, m.p[i + 2]); zmax = Math.max(zmax, m.p[i + 2]);
    }
  });
  if (!isFinite(xmin)) { xmin = -0.5; xmax = 0.5; zmin = -0.2; zmax = 0.2; }

  // The robot's size: the radius of the sphere around its box in one frame (nodes, feet and
  // torso; both feet, so the stride walked in a step is inside), the largest over the walk.
  // The camera distances, the drawn thickness and the reaction arrows follow from it, so that
  // every robot is framed alike (SPEJBL: 0.32 m, the 86 kg humanoid: 1.0 m).
  function frameBox(m, f) {
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let k = 0; k < NP; k++) {
      const a = (f * NP + k) * 3;
      for (let i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], m.p[a + i]); hi[i] = Math.max(hi[i], m.p[a + i]); }
    }
    return { lo: lo, hi: hi };
  }
  let SIZE = 0;
  motions.forEach(function (m) {
    for (let f = 0; f < m.frames; f++) {
      const b = frameBox(m, f);
      SIZE = Math.max(SIZE, 0.5 * Math.hypot(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]));
    }
  });
  if (!(SIZE > 0)) SIZE = 0.3;
  const ARROW_PER_WEIGHT = 0.635 * SIZE; // m of arrow for m·g (SPEJBL: 0.2 m)
  const LINK_RADIUS = 0.035 * SIZE; // m, drawn thickness of the skeleton (SPEJBL: 11 mm)

  // ---- vector helpers ----
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function norm(a) { const n = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / n, a[1] / n, a[2] / n]; }

  // ---- sampling a motion at time t (linear interpolation between display frames) ----
  function at(m, t) {
    const x = Math.max(0, Math.min(m.frames - 1, t * RATE));
    const i = Math.min(Math.floor(x), m.frames - 1);
    const j = Math.min(i + 1, m.frames - 1);
    return { i: i, j: j, a: x - i };
  }
  function point(m, s, k) {
    const a = (s.i * NP + k) * 3, b = (s.j * NP + k) * 3, w = s.a;
    return [m.p[a] + w * (m.p[b] - m.p[a]), m.p[a + 1] + w * (m.p[b + 1] - m.p[a + 1]),
      m.p[a + 2] + w * (m.p[b + 2] - m.p[a + 2])];
  }
  function pointAtFrame(m, f, k) {
    const a = (f * NP + k) * 3;
    return [m.p[a], m.p[a + 1], m.p[a + 2]];
  }
  // Load on foot `foot` (0 right, 1 left) at frame f: {cop, force} or null.
  function loadAtFrame(m, f, foot) {
    const a = (f * 2 + foot) * 6;
    const force = [m.l[a + 3], m.l[a + 4], m.l[a + 5]];
    if (force[0] === 0 && force[1] === 0 && force[2] === 0) return null;
    return { cop: [m.l[a], m.l[a + 1], m.l[a + 2]], force: force };
  }
  function loadAt(m, s, foot) {
    const a = loadAtFrame(m, s.i, foot), b = loadAtFrame(m, s.j, foot);
    if (!a || !b) return a || b;
    const w = s.a;
    return { cop: add(a.cop, scale(sub(b.cop, a.cop), w)), force: add(a.force, scale(sub(b.force, a.force), w)) };
  }
  function phaseAt(m, t) {
    for (let k = 0; k < m.phases.length; k++) {
      if (t < m.phases[k][1] || k === m.phases.length - 1) return k;
    }
    return 0;
  }

  // ---- camera ----
  // `fit`: the camera distance in units of the distance at which the robot's sphere (SIZE)
  // just fills the view's height: 1.15 leaves a margin of 15 %.
  const VIEWS = {
    persp: { az: 24, el: 15, fit: 1.15 },
    side: { az: 0, el: 3, fit: 1.32 },
    front: { az: 90, el: 4, fit: 1.19 },
    top: { az: 0, el: 88, fit: 1.64 },
  };
  const cam = { az: 0, el: 0, dist: 1, target: [0, 0.5 * SIZE, 0], follow: true, fov: 30 };
  const FIT_DIST = SIZE / Math.sin(cam.fov * Math.PI / 360);
  function setView(name) {
    const v = VIEWS[name] || VIEWS.persp;
    cam.az = v.az; cam.el = v.el; cam.dist = v.fit * FIT_DIST;
    cam.follow = true;
    followBox.checked = true;
    dirty = true;
  }
  let basis = null;
  function updateBasis(w, h) {
    const az = cam.az * Math.PI / 180, el = cam.el * Math.PI / 180;
    const off = [Math.cos(el) * Math.sin(az), Math.sin(el), Math.cos(el) * Math.cos(az)];
    const eye = add(cam.target, scale(off, cam.dist));
    const f = norm(sub(cam.target, eye));
    let r = cross(f, [0, 1, 0]);
    if (Math.hypot(r[0], r[1], r[2]) < 1e-6) r = [1, 0, 0];
    r = norm(r);
    const u = cross(r, f);
    const F = 0.5 * h / Math.tan(cam.fov * Math.PI / 360);
    basis = { eye: eye, f: f, r: r, u: u, F: F, cx: 0.5 * w, cy: 0.5 * h };
  }
  const NEAR = 0.02;
  function toCam(p) { const d = sub(p, basis.eye); return [dot(d, basis.r), dot(d, basis.u), dot(d, basis.f)]; }
  function proj(c) { return [basis.cx + basis.F * c[0] / c[2], basis.cy - basis.F * c[1] / c[2]]; }
  // A segment clipped to the near plane, in camera space; null when behind.
  function clipSeg(a, b) {
    if (a[2] < NEAR && b[2] < NEAR) return null;
    if (a[2] < NEAR) { const s = (NEAR - a[2]) / (b[2] - a[2]); a = add(a, scale(sub(b, a), s)); }
    if (b[2] < NEAR) { const s = (NEAR - b[2]) / (a[2] - b[2]); b = add(b, scale(sub(a, b), s)); }
    return [a, b];
  }
  function clipPoly(pts) {
    const out = [];
    for (let k = 0; k < pts.length; k++) {
      const a = pts[k], b = pts[(k + 1) % pts.length];
      const ina = a[2] >= NEAR, inb = b[2] >= NEAR;
      if (ina) out.push(a);
      if (ina !== inb) { const s = (NEAR - a[2]) / (b[2] - a[2]); out.push(add(a, scale(sub(b, a), s))); }
    }
    return out;
  }

  // ---- canvas ----
  const canvas = document.getElementById('view');
  const ctx = canvas.getContext('2d');
  const tl = document.getElementById('timeline');
  const tctx = tl.getContext('2d');
  let W = 0, H = 0, dpr = 1;
  function resize() {
    dpr = window.devicePixelRatio || 1;
    W = Math.max(200, canvas.clientWidth); H = Math.max(200, canvas.clientHeight);
    canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
    tl.width = Math.round(Math.max(200, tl.clientWidth) * dpr);
    tl.height = Math.round(Math.max(30, tl.clientHeight) * dpr);
    dirty = true;
  }

  // ---- drawing ----
  function rgba(hex, a) {
    const n = parseInt(hex.slice(1), 16);
    return 'rgba(' + (n >> 16 & 255) + ',' + (n >> 8 & 255) + ',' + (n & 255) + ',' + a + ')';
  }
  function shade(hex, k) {
    const n = parseInt(hex.slice(1), 16);
    const c = [n >> 16 & 255, n >> 8 & 255, n & 255].map(function (v) { return Math.round(Math.min(255, v * k)); });
    return '#' + c.map(function (v) { return (v < 16 ? '0' : '') + v.toString(16); }).join('');
  }
  function line3(g, a, b, color, width) {
    const s = clipSeg(toCam(a), toCam(b));
    if (!s) return;
    const p = proj(s[0]), q = proj(s[1]);
    g.strokeStyle = color; g.lineWidth = width;
    g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke();
  }
  function polyline3(g, pts, color, width) {
    if (pts.length < 2) return;
    g.strokeStyle = color; g.lineWidth = width; g.lineJoin = 'round'; g.lineCap = 'round';
    g.beginPath();
    let open = false;
    for (let k = 1; k < pts.length; k++) {
      const s = clipSeg(toCam(pts[k - 1]), toCam(pts[k]));
      if (!s) { open = false; continue; }
      const p = proj(s[0]), q = proj(s[1]);
      if (!open) g.moveTo(p[0], p[1]);
      g.lineTo(q[0], q[1]);
      open = true;
    }
    g.stroke();
  }
  function fillPoly3(g, pts, fill, stroke, width) {
    const c = clipPoly(pts.map(toCam));
    if (c.length < 3) return;
    g.beginPath();
    c.forEach(function (v, k) { const p = proj(v); if (k) g.lineTo(p[0], p[1]); else g.moveTo(p[0], p[1]); });
    g.closePath();
    if (fill) { g.fillStyle = fill; g.fill(); }
    if (stroke) { g.strokeStyle = stroke; g.lineWidth = width || 1; g.stroke(); }
  }

  function drawGround(g) {
    const x0 = Math.floor((xmin - 1.0) * 10) / 10, x1 = Math.ceil((xmax + 1.0) * 10) / 10;
    const z0 = Math.floor((zmin - 1.0) * 10) / 10, z1 = Math.ceil((zmax + 1.0) * 10) / 10;
    fillPoly3(g, [[x0, 0, z0], [x1, 0, z0], [x1, 0, z1], [x0, 0, z1]], '#eef0e8', null);
    for (let k = Math.round(x0 * 10); k <= Math.round(x1 * 10); k++) {
      const major = k % 5 === 0;
      line3(g, [k / 10, 0, z0], [k / 10, 0, z1], major ? '#a9ae9e' : '#d3d7ca', major ? 1.4 : 1);
    }
    for (let k = Math.round(z0 * 10); k <= Math.round(z1 * 10); k++) {
      line3(g, [x0, 0, k / 10], [x1, 0, k / 10], k === 0 ? '#a9ae9e' : '#d3d7ca', k === 0 ? 1.4 : 1);
    }
    // Distance labels every 0.5 m along the walking direction, beside the robot's left foot.
    g.fillStyle = '#6b705c';
    g.font = '12px sans-serif';
    g.textAlign = 'center';
    for (let k = Math.ceil(x0 * 2); k <= Math.floor(x1 * 2); k++) {
      [zmin - 0.12].forEach(function (z) {
        const c = toCam([k / 2, 0, z]);
        if (c[2] < NEAR) return;
        const p = proj(c);
        g.fillText((k / 2).toFixed(1) + ' m', p[0], p[1]);
      });
    }
    // World axes at the origin: X forward, Y up, Z right.
    const axes = [[[0.1, 0, 0], '#c0392b', 'x forward'], [[0, 0.1, 0], '#27ae60', 'y up'], [[0, 0, 0.1], '#2e86c1', 'z right']];
    axes.forEach(function (a) {
      line3(g, [0, 0.001, 0], a[0], a[1], 2);
      const c = toCam(a[0]);
      if (c[2] > NEAR) { const p = proj(c); g.fillStyle = a[1]; g.fillText(a[2], p[0], p[1] - 4); }
    });
  }

  function stanceFootIndex(m, k) { return m.phases[k][2]; }

  // Footprints (stance sole at the middle of each half step) and CoP trails on the ground.
  function drawGroundMarks(g, m, t) {
    const st = m.style;
    const now = phaseAt(m, t);
    m.phases.forEach(function (ph, k) {
      const f = Math.min(m.frames - 1, Math.round(0.5 * (ph[0] + ph[1]) * RATE));
      const base = ph[2] === 0 ? FOOT_R : FOOT_L;
      const pts = [0, 1, 2, 3].map(function (c) { const p = pointAtFrame(m, f, base + c); return [p[0], 0.0005, p[2]]; });
      g.setLineDash(m.key === 'plan' ? [5, 4] : []);
      fillPoly3(g, pts, null, st.print, k === now ? 2 : 1);
      g.setLineDash([]);
    });
    if (!showCop.checked) return;
    for (let k = 0; k <= now; k++) {
      const ph = m.phases[k];
      const foot = stanceFootIndex(m, k);
      const f0 = Math.ceil(ph[0] * RATE), f1 = Math.min(m.frames - 1, Math.floor(Math.min(t, ph[1]) * RATE));
      const pts = [];
      for (let f = f0; f <= f1; f++) {
        const l = loadAtFrame(m, f, foot);
        if (l) pts.push([l.cop[0], l.cop[1] + 0.001, l.cop[2]]);
      }
      polyline3(g, pts, rgba(st.cop, k === now ? 0.95 : 0.35), k === now ? 2.5 : 1.5);
    }
  }

  function drawShadow(g, m, s) {
    const nodes = [];
    for (let k = 0; k < NN; k++) { const p = point(m, s, k); nodes.push([p[0], 0.0002, p[2]]); }
    const col = m.key === 'plan' ? 'rgba(0,0,0,0.05)' : 'rgba(0,0,0,0.13)';
    D.segments.forEach(function (sg) {
      const a = toCam(nodes[sg[0]]), b = toCam(nodes[sg[1]]);
      const c = clipSeg(a, b);
      if (!c) return;
      line3(g, nodes[sg[0]], nodes[sg[1]], col, Math.max(2, 2 * LINK_RADIUS * basis.F / Math.max(NEAR, 0.5 * (c[0][2] + c[1][2]))));
    });
    [FOOT_R, FOOT_L, TORSO].forEach(function (b) {
      const pts = [0, 1, 2, 3, 4, 5, 6, 7].map(function (c) { const p = point(m, s, b + c); return [p[0], 0.0002, p[2]]; });
      fillPoly3(g, hull2(pts), col, null);
    });
  }
  // Convex hull in the ground plane (x, z) of points lying on it.
  function hull2(pts) {
    const p = pts.slice().sort(function (a, b) { return a[0] - b[0] || a[2] - b[2]; });
    const cr = function (o, a, b) { return (a[0] - o[0]) * (b[2] - o[2]) - (a[2] - o[2]) * (b[0] - o[0]); };
    const lo = [], hi = [];
    p.forEach(function (v) { while (lo.length >= 2 && cr(lo[lo.length - 2], lo[lo.length - 1], v) <= 0) lo.pop(); lo.push(v); });
    p.slice().reverse().forEach(function (v) { while (hi.length >= 2 && cr(hi[hi.length - 2], hi[hi.length - 1], v) <= 0) hi.pop(); hi.push(v); });
    return lo.slice(0, -1).concat(hi.slice(0, -1));
  }

  // The robot, the reaction arrows and the CoP as depth-sorted primitives.
  function robotPrimitives(out, m, s) {
    const st = m.style, alpha = st.alpha;
    const nodes = [];
    for (let k = 0; k < NN; k++) nodes.push(point(m, s, k));
    if (st.wire) { wirePrimitives(out, m, s, nodes); loadPrimitives(out, m, s); return; }
    D.segments.forEach(function (sg) {
      const a = toCam(nodes[sg[0]]), b = toCam(nodes[sg[1]]);
      const c = clipSeg(a, b);
      if (!c) return;
      const color = rgba(st.legs[sg[2]], alpha);
      out.push({
        z: 0.5 * (c[0][2] + c[1][2]),
        draw: function (g) {
          const p = proj(c[0]), q = proj(c[1]);
          const w = 2 * LINK_RADIUS * basis.F / Math.max(NEAR, 0.5 * (c[0][2] + c[1][2]));
          g.lineCap = 'round';
          g.strokeStyle = rgba('#111111', 0.5 * alpha); g.lineWidth = w + 2;
          g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke();
          g.strokeStyle = color; g.lineWidth = w;
          g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke();
        },
      });
    });
    nodes.forEach(function (n, k) {
      const c = toCam(n);
      if (c[2] < NEAR) return;
      out.push({
        z: c[2] - 0.002,
        draw: function (g) {
          const p = proj(c), r = 1.25 * LINK_RADIUS * basis.F / c[2];
          g.fillStyle = rgba(k === 0 || k === NN - 1 ? '#555555' : '#f4f4f4', alpha);
          g.strokeStyle = rgba('#222222', alpha); g.lineWidth = 1;
          g.beginPath(); g.arc(p[0], p[1], Math.max(1.5, r), 0, 2 * Math.PI); g.fill(); g.stroke();
        },
      });
    });
    boxPrimitives(out, m, s, FOOT_R, st.foot[0], alpha);
    boxPrimitives(out, m, s, FOOT_L, st.foot[1], alpha);
    boxPrimitives(out, m, s, TORSO, st.torso, alpha);
    loadPrimitives(out, m, s);
  }
  // The ground reaction of each loaded foot as an arrow at its CoP.
  function loadPrimitives(out, m, s) {
    const st = m.style, alpha = st.alpha;
    if (showForce.checked) {
      for (let foot = 0; foot < 2; foot++) {
        const l = loadAt(m, s, foot);
        if (!l) continue;
        arrowPrimitive(out, l.cop, add(l.cop, scale(l.force, ARROW_PER_WEIGHT / D.weight)), st.arrow, alpha, st.wire ? 2 : 4.5);
        const c = toCam(l.cop);
        if (c[2] > NEAR) {
          out.push({
            z: c[2] - 0.01,
            draw: function (g) {
              const p = proj(c);
              g.beginPath(); g.arc(p[0], p[1], st.wire ? 6 : 4.5, 0, 2 * Math.PI);
              if (st.wire) { g.strokeStyle = st.cop; g.lineWidth = 2; g.stroke(); }
              else { g.fillStyle = st.cop; g.strokeStyle = '#ffffff'; g.lineWidth = 1.5; g.fill(); g.stroke(); }
            },
          });
        }
      }
    }
  }
  const BOX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]];
  function wireLine(out, a, b, color, width, dash) {
    const c = clipSeg(toCam(a), toCam(b));
    if (!c) return;
    out.push({
      z: 0.5 * (c[0][2] + c[1][2]),
      draw: function (g) {
        const p = proj(c[0]), q = proj(c[1]);
        g.setLineDash(dash || []);
        g.lineCap = 'round'; g.strokeStyle = color; g.lineWidth = width;
        g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke();
        g.setLineDash([]);
      },
    });
  }
  function wirePrimitives(out, m, s, nodes) {
    const st = m.style;
    D.segments.forEach(function (sg) { wireLine(out, nodes[sg[0]], nodes[sg[1]], rgba(st.legs[sg[2]], st.alpha), 3); });
    [[FOOT_R, st.foot[0]], [FOOT_L, st.foot[1]], [TORSO, st.torso]].forEach(function (b) {
      const pts = [];
      for (let c = 0; c < 8; c++) pts.push(point(m, s, b[0] + c));
      BOX_EDGES.forEach(function (e) { wireLine(out, pts[e[0]], pts[e[1]], rgba(b[1], 0.85), 1.8); });
    });
    nodes.forEach(function (n) {
      const c = toCam(n);
      if (c[2] < NEAR) return;
      out.push({
        z: c[2] - 0.002,
        draw: function (g) {
          const p = proj(c);
          g.strokeStyle = rgba(st.legs[0], st.alpha); g.lineWidth = 2;
          g.beginPath(); g.arc(p[0], p[1], 4, 0, 2 * Math.PI); g.stroke();
        },
      });
    });
  }
  // A box is one primitive, sorted by its centre: its front faces never overlap each other,
  // and sorting whole boxes is steadier than sorting faces of neighbouring boxes.
  function boxPrimitives(out, m, s, base, color, alpha) {
    const pts = [];
    for (let c = 0; c < 8; c++) pts.push(point(m, s, base + c));
    let centre = [0, 0, 0];
    pts.forEach(function (p) { centre = add(centre, scale(p, 1 / 8)); });
    const faces = [];
    BOX_FACES.forEach(function (face) {
      const fp = face.map(function (i) { return pts[i]; });
      let fc = [0, 0, 0];
      fp.forEach(function (p) { fc = add(fc, scale(p, 0.25)); });
      const n = norm(sub(fc, centre));
      if (dot(n, sub(basis.eye, fc)) <= 0) return; // back face
      const cs = fp.map(toCam);
      if (cs.some(function (c) { return c[2] < NEAR; })) return;
      faces.push({ cs: cs, light: 0.62 + 0.38 * Math.max(0, dot(n, LIGHT)) });
    });
    if (!faces.length) return;
    out.push({
      z: toCam(centre)[2],
      draw: function (g) {
        faces.forEach(function (f) {
          g.beginPath();
          f.cs.forEach(function (c, k) { const p = proj(c); if (k) g.lineTo(p[0], p[1]); else g.moveTo(p[0], p[1]); });
          g.closePath();
          g.fillStyle = rgba(shade(color, f.light), alpha); g.fill();
          g.strokeStyle = rgba('#111111', 0.55 * alpha); g.lineWidth = 1; g.stroke();
        });
      },
    });
  }
  function arrowPrimitive(out, a, b, color, alpha, width) {
    const s = clipSeg(toCam(a), toCam(b));
    if (!s) return;
    out.push({
      z: Math.min(s[0][2], s[1][2]) - 0.02,
      draw: function (g) {
        const p = proj(s[0]), q = proj(s[1]);
        const dx = q[0] - p[0], dy = q[1] - p[1], L = Math.hypot(dx, dy);
        if (L < 1) return;
        const hl = Math.min(8 + 2 * width, 0.35 * L), hw = 0.45 * hl;
        const ux = dx / L, uy = dy / L;
        g.strokeStyle = rgba(color, Math.max(alpha, 0.7)); g.fillStyle = g.strokeStyle;
        g.lineWidth = width; g.lineCap = 'round';
        g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0] - ux * hl, q[1] - uy * hl); g.stroke();
        g.beginPath(); g.moveTo(q[0], q[1]);
        g.lineTo(q[0] - ux * hl - uy * hw, q[1] - uy * hl + ux * hw);
        g.lineTo(q[0] - ux * hl + uy * hw, q[1] - uy * hl - ux * hw);
        g.closePath(); g.fill();
      },
    });
  }

  // ---- the frame ----
  let t = 0, playing = true, speed = 1, dirty = true, lastNow = null, drawn = {};
  function followTarget() {
    const m = (byKey.simulation && byKey.simulation.visible) ? byKey.simulation : motions.find(function (x) { return x.visible; }) || motions[0];
    if (!m || m.frames === 0) return;
    // The centre of the robot's box in the frame shown.
    const b = frameBox(m, Math.min(m.frames - 1, Math.round(t * RATE)));
    cam.target = scale(add(b.lo, b.hi), 0.5);
  }
  // The robot's box on the screen (CSS px; every drawn point of every visible motion),
  // exposed for the browser test: the whole robot is in view when it lies inside [0, W]×[0, H].
  function screenBox() {
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    motions.filter(function (m) { return m.visible && m.frames > 0; }).forEach(function (m) {
      const s = at(m, t);
      for (let k = 0; k < NP; k++) {
        const c = toCam(point(m, s, k));
        if (c[2] < NEAR) { x0 = y0 = -Infinity; x1 = y1 = Infinity; continue; }
        const p = proj(c);
        x0 = Math.min(x0, p[0]); x1 = Math.max(x1, p[0]); y0 = Math.min(y0, p[1]); y1 = Math.max(y1, p[1]);
      }
    });
    return [x0, y0, x1, y1, W, H].map(function (v) { return v.toFixed(1); }).join(' ');
  }
  function draw() {
    if (cam.follow) followTarget();
    const g = ctx;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    const sky = g.createLinearGradient(0, 0, 0, H);
    sky.addColorStop(0, '#f7f9fc'); sky.addColorStop(1, '#dfe6ee');
    g.fillStyle = sky; g.fillRect(0, 0, W, H);
    updateBasis(W, H);
    drawGround(g);
    const visible = motions.filter(function (m) { return m.visible && m.frames > 0; });
    visible.forEach(function (m) { drawGroundMarks(g, m, t); });
    if (showShadow.checked) visible.filter(function (m) { return !m.style.wire; }).forEach(function (m) { drawShadow(g, m, at(m, t)); });
    // Solid bodies depth-sorted together, then the wireframes over them.
    drawn = {};
    [false, true].forEach(function (wire) {
      const prims = [];
      visible.filter(function (m) { return !!m.style.wire === wire; }).forEach(function (m) {
        const before = prims.length;
        robotPrimitives(prims, m, at(m, t));
        drawn[m.key] = prims.length - before;
      });
      prims.sort(function (a, b) { return b.z - a.z; });
      prims.forEach(function (p) { p.draw(g); });
    });
    drawTimeline();
    updateReadout();
    document.body.setAttribute('data-robot-box', screenBox());
  }

  // ---- timeline: half steps (stance side), touchdowns, cursor ----
  function drawTimeline() {
    const g = tctx, w = tl.width / dpr, h = tl.height / dpr;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = '#ffffff'; g.fillRect(0, 0, w, h);
    const left = 86, right = 10, span = Math.max(1e-6, duration);
    const X = function (tt) { return left + (w - left - right) * tt / span; };
    const rows = motions.length;
    const rh = (h - 16) / rows;
    g.font = '11px sans-serif'; g.textBaseline = 'middle';
    motions.forEach(function (m, r) {
      const y0 = r * rh + 2;
      g.fillStyle = '#333'; g.textAlign = 'left';
      g.fillText(m.key, 4, y0 + 0.5 * rh);
      m.phases.forEach(function (ph) {
        g.fillStyle = ph[2] === 0 ? rgba(m.style.legs[0], 0.28) : rgba(m.style.legs[2], 0.16);
        g.fillRect(X(ph[0]), y0 + 2, Math.max(1, X(ph[1]) - X(ph[0])), rh - 4);
        if (X(ph[1]) - X(ph[0]) > 18) {
          g.fillStyle = '#444'; g.textAlign = 'center';
          g.fillText(ph[2] === 0 ? 'R' : 'L', 0.5 * (X(ph[0]) + X(ph[1])), y0 + 0.5 * rh);
        }
      });
      g.fillStyle = m.style.legs[0];
      m.touchdowns.forEach(function (td) {
        const x = X(td);
        g.beginPath(); g.moveTo(x - 4, y0 + 1); g.lineTo(x + 4, y0 + 1); g.lineTo(x, y0 + 8); g.closePath(); g.fill();
        g.fillRect(x - 0.5, y0 + 1, 1, rh - 2);
      });
    });
    g.fillStyle = '#666'; g.textAlign = 'center';
    for (let k = 0; k <= Math.floor(span * 2); k++) {
      const x = X(k / 2);
      g.fillRect(x, h - 14, 1, 4);
      g.fillText((k / 2).toFixed(1) + ' s', x, h - 5);
    }
    g.fillStyle = '#c0392b';
    g.fillRect(X(t) - 1, 0, 2, h - 14);
  }

  // ---- controls ----
  const $ = function (id) { return document.getElementById(id); };
  const playBtn = $('play'), slider = $('time'), clock = $('clock'), speedSel = $('speed');
  const showForce = $('show-force'), showCop = $('show-cop'), showShadow = $('show-shadow');
  const followBox = $('follow'), readout = $('readout');
  slider.max = String(Math.round(duration * 1000));
  function setTime(tt) { t = Math.max(0, Math.min(duration, tt)); dirty = true; }
  function setPlaying(p) {
    playing = p;
    playBtn.textContent = p ? '❚❚ Pause' : '▶ Play';
    playBtn.setAttribute('aria-pressed', p ? 'true' : 'false');
    lastNow = null;
  }
  playBtn.addEventListener('click', function () { if (!playing && t >= duration) t = 0; setPlaying(!playing); });
  slider.addEventListener('input', function () { setPlaying(false); setTime(Number(slider.value) / 1000); });
  speedSel.addEventListener('change', function () { speed = Number(speedSel.value); });
  [showForce, showCop, showShadow].forEach(function (b) { b.addEventListener('change', function () { dirty = true; }); });
  followBox.addEventListener('change', function () { cam.follow = followBox.checked; dirty = true; });
  motions.forEach(function (m) {
    const b = $('show-' + m.key);
    if (b) b.addEventListener('change', function () { m.visible = b.checked; dirty = true; });
  });
  Array.prototype.forEach.call(root.querySelectorAll('[data-view]'), function (b) {
    b.addEventListener('click', function () { setView(b.getAttribute('data-view')); });
  });
  const fullBtn = $('full');
  function setFull(on) {
    root.classList.toggle('full', on);
    fullBtn.setAttribute('aria-pressed', on ? 'true' : 'false');
    fullBtn.textContent = on ? '⤡ leave full window' : '⤢ full window';
    resize();
  }
  fullBtn.addEventListener('click', function () { setFull(!root.classList.contains('full')); });
  document.addEventListener('keydown', function (e) {
    if (e.key === 'Escape' && root.classList.contains('full')) { setFull(false); return; }
    if (e.target && (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') && e.target.type !== 'checkbox') return;
    if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
    else if (e.key === 'ArrowRight') { setPlaying(false); setTime(t + 1 / RATE); }
    else if (e.key === 'ArrowLeft') { setPlaying(false); setTime(t - 1 / RATE); }
  });
  function seekFromTimeline(e) {
    const r = tl.getBoundingClientRect();
    const left = 86, right = 10;
    setPlaying(false);
    setTime((e.clientX - r.left - left) / Math.max(1, r.width - left - right) * duration);
  }
  let seeking = false;
  tl.addEventListener('pointerdown', function (e) { seeking = true; tl.setPointerCapture(e.pointerId); seekFromTimeline(e); });
  tl.addEventListener('pointermove', function (e) { if (seeking) seekFromTimeline(e); });
  tl.addEventListener('pointerup', function () { seeking = false; });

  // Orbit (drag), pan (right or shift drag), zoom (wheel, pinch), reset (double-click).
  const pointers = new Map();
  let mode = 'orbit', pinch = 0;
  canvas.addEventListener('contextmenu', function (e) { e.preventDefault(); });
  canvas.addEventListener('pointerdown', function (e) {
    canvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, [e.clientX, e.clientY]);
    mode = (e.button === 2 || e.shiftKey) ? 'pan' : 'orbit';
    if (pointers.size === 2) pinch = spread();
  });
  function spread() {
    const v = Array.from(pointers.values());
    return Math.hypot(v[0][0] - v[1][0], v[0][1] - v[1][1]);
  }
  canvas.addEventListener('pointermove', function (e) {
    const prev = pointers.get(e.pointerId);
    if (!prev) return;
    const dx = e.clientX - prev[0], dy = e.clientY - prev[1];
    pointers.set(e.pointerId, [e.clientX, e.clientY]);
    if (pointers.size >= 2) {
      const s = spread();
      if (pinch > 0 && s > 0) cam.dist = clampDist(cam.dist * pinch / s);
      pinch = s;
    } else if (mode === 'pan') {
      const k = cam.dist / basis.F;
      cam.target = add(cam.target, add(scale(basis.r, -dx * k), scale(basis.u, dy * k)));
      cam.follow = false; followBox.checked = false;
    } else {
      cam.az -= dx * 0.4;
      cam.el = Math.max(1, Math.min(89, cam.el + dy * 0.3));
    }
    dirty = true;
  });
  function release(e) { pointers.delete(e.pointerId); if (pointers.size < 2) pinch = 0; }
  canvas.addEventListener('pointerup', release);
  canvas.addEventListener('pointercancel', release);
  canvas.addEventListener('wheel', function (e) {
    e.preventDefault();
    cam.dist = clampDist(cam.dist * Math.exp(0.0015 * e.deltaY));
    dirty = true;
  }, { passive: false });
  canvas.addEventListener('dblclick', function () { setView('persp'); });
  function clampDist(d) { return Math.max(0.1 * FIT_DIST, Math.min(6 * FIT_DIST, d)); }

  function fmt(x, n) { return (x >= 0 ? '' : '−') + Math.abs(x).toFixed(n); }
  function updateReadout() {
    slider.value = String(Math.round(t * 1000));
    clock.textContent = 't = ' + t.toFixed(3) + ' s / ' + duration.toFixed(2) + ' s';
    const lines = motions.filter(function (m) { return m.frames > 0; }).map(function (m) {
      const k = phaseAt(m, t), ph = m.phases[k];
      const s = at(m, t);
      const l = loadAt(m, s, ph[2]);
      const fnorm = l ? Math.hypot(l.force[0], l.force[1], l.force[2]) : 0;
      return '<span class="swatch" style="background:' + m.style.legs[0] + '"></span><b>' + m.key + '</b>: half step ' +
        (k + 1) + '/' + m.phases.length + ', ' + (ph[2] === 0 ? 'right' : 'left') + ' foot in stance, |F| = ' +
        fmt(fnorm, 1) + ' N (' + fmt(fnorm / D.weight, 2) + ' m·g)';
    });
    readout.innerHTML = lines.join('<br>');
  }

  // Legend, from the colours above.
  const legend = $('legend');
  if (legend) {
    const items = motions.map(function (m) {
      const st = m.style;
      return '<li><span class="swatch" style="background:' + rgba(st.legs[0], Math.max(st.alpha, 0.6)) + '"></span>' +
        '<span class="swatch" style="background:' + rgba(st.legs[2], Math.max(st.alpha, 0.6)) + '"></span>' +
        st.label + ' — right leg dark, left leg light</li>';
    });
    items.push('<li><span class="swatch arrow" style="background:' + STYLE.simulation.arrow + '"></span>' +
      '<span class="swatch arrow" style="background:' + STYLE.plan.arrow + '"></span>' +
      'ground reaction on each loaded foot, at its CoP (' + Math.round(ARROW_PER_WEIGHT * 100) + ' cm = m·g = ' + D.weight.toFixed(1) + ' N)</li>');
    items.push('<li><span class="swatch dot" style="background:' + STYLE.simulation.cop + '"></span>' +
      '<span class="swatch dot" style="background:' + STYLE.plan.cop + '"></span>centre of pressure and its trail; soles outlined on the ground</li>');
    legend.innerHTML = '<b>' + D.robot + '</b><ul>' + items.join('') + '</ul>';
  }

  // Start: the URL may ask for a time and a view, as a query or a fragment
  // (index.html?t=2.3&view=side&play=1#player scrolls to the player too).
  const hash = {};
  ((window.location.search || '').replace(/^\?/, '') + '&' + (window.location.hash || '').replace(/^#/, '')).split('&').forEach(function (kv) {
    const p = kv.split('=');
    if (p[0]) hash[p[0]] = decodeURIComponent(p[1] || '');
  });
  window.addEventListener('resize', resize);
  if (hash.full === '1') setFull(true); else resize();
  setView(hash.view || 'persp');
  if (hash.t !== undefined) { setTime(Number(hash.t) || 0); setPlaying(hash.play === '1'); } else setPlaying(true);
  draw();
  dirty = false;
  document.body.setAttribute('data-player', 'ready');
  // What the first frame drew, per motion (read by the browser test).
  document.body.setAttribute('data-primitives', motions.map(function (m) { return m.key + ':' + (drawn[m.key] || 0); }).join(' '));
  document.body.setAttribute('data-frames', motions.map(function (m) { return m.key + ':' + m.frames; }).join(' '));

  function tick(now) {
    if (playing) {
      if (lastNow !== null) {
        t += Math.min(0.1, (now - lastNow) / 1000) * speed;
        if (t > duration) t = 0;
        dirty = true;
      }
      lastNow = now;
    }
    if (dirty) { draw(); dirty = false; }
    window.requestAnimationFrame(tick);
  }
  window.requestAnimationFrame(tick);
})();
