// The hil-runner view: draws a run over the map, live (server-sent events)
// or recorded (the whole run fetched, played here with play, pause, speed and seek).
'use strict';
(function () {
  const NS = 'http://www.w3.org/2000/svg';
  const MAX_EVENTS_SHOWN = 1000;
  const MAX_PLOT_POINTS = 1500;
  const $ = (id) => document.getElementById(id);
  const st = {
    scene: null, frames: [], shown: -1, end: null, dropped: 0,
    truePts: [], estPts: [], xte: [], mocap: null, estimate: null, hidden: [],
    playing: true, speed: 1, playT: 0, lastTick: 0,
  };
  let overlay, trueTrail, estTrail, robot, estMarker, wpGroup, othersGroup, sightsGroup;
  // the other robots of a world: Okabe and Ito's colour-blind-safe palette, as route.svg
  const ROBOT_COLOURS = ['#0072b2', '#009e73', '#cc79a7', '#e69f00', '#56b4e9', '#d55e00', '#000000'];
  const others = new Map();

  function el(name, attrs) {
    const e = document.createElementNS(NS, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    return e;
  }
  function status(text) { $('status').textContent = text; }

  async function main() {
    const scene = await (await fetch('api/scene')).json();
    st.scene = scene;
    $('title').textContent = scene.title;
    document.title = scene.title + ' · hil-runner view';
    $('map').innerHTML = scene.svg;
    const svg = $('map').querySelector('svg');
    const f = scene.frame;
    overlay = el('g', { id: 'overlay', transform: `matrix(${f.scale} 0 0 ${-f.scale} ${f.x0} ${f.y0})` });
    wpGroup = el('g', { id: 'waypoints', fill: '#1f4fd1' });
    trueTrail = el('polyline', { id: 'true-trail', fill: 'none', stroke: '#d6261b', 'stroke-width': 2, 'vector-effect': 'non-scaling-stroke', points: '' });
    estTrail = el('polyline', { id: 'estimate-trail', fill: 'none', stroke: '#e68a00', 'stroke-width': 1.5, 'stroke-dasharray': '5 3', 'vector-effect': 'non-scaling-stroke', points: '' });
    estMarker = el('circle', { id: 'estimate', r: 0.025, fill: '#e68a00', stroke: 'white', 'stroke-width': 1, 'vector-effect': 'non-scaling-stroke', visibility: 'hidden' });
    robot = el('g', { id: 'robot', visibility: 'hidden' });
    robot.appendChild(el('circle', { r: 0.0485, fill: '#111', 'fill-opacity': 0.85, stroke: 'white', 'stroke-width': 1.5, 'vector-effect': 'non-scaling-stroke' }));
    robot.appendChild(el('polygon', { points: '0.045,0 0.005,0.025 0.005,-0.025', fill: '#ffd000' }));
    othersGroup = el('g', { id: 'others' });
    // lines of sight to a robot's markers that another robot hides: to the camera, dashed
    sightsGroup = el('g', { id: 'hidden-sights', stroke: '#d6261b', 'stroke-width': 1.5, 'stroke-dasharray': '3 3' });
    overlay.append(wpGroup, sightsGroup, othersGroup, trueTrail, estTrail, estMarker, robot);
    svg.appendChild(overlay);
    if (scene.max_cross_track_m != null) $('xte-limit').setAttribute('visibility', 'visible');
    if (scene.mode === 'replay') { $('verdict').textContent = 'replaying…'; await replay(); } else live();
  }

  // ---- live: server-sent events ----
  function live() {
    const es = new EventSource('api/events');
    es.addEventListener('history', (e) => {
      for (const f of JSON.parse(e.data)) st.frames.push(f);
      status('live');
      schedule();
    });
    es.addEventListener('frame', (e) => { st.frames.push(JSON.parse(e.data)); schedule(); });
    es.addEventListener('lag', (e) => { st.dropped += JSON.parse(e.data).dropped; $('dropped').textContent = st.dropped; });
    es.addEventListener('end', (e) => {
      es.close();
      render(st.frames.length - 1);
      showEnd(JSON.parse(e.data));
      status('run over');
    });
    es.onerror = () => { if (!st.end) status('connection lost; retrying…'); };
  }
  let pending = false;
  function schedule() {
    if (pending) return;
    pending = true;
    setTimeout(() => { pending = false; render(st.frames.length - 1); }, 40);
  }

  // ---- replay: the whole recording, played here ----
  async function replay() {
    const rec = await (await fetch('api/recording')).json();
    st.frames = rec.frames;
    const seek = $('seek');
    $('controls').hidden = false;
    seek.max = Math.max(0, st.frames.length - 1);
    status('recorded run: ' + st.frames.length + ' frames');
    $('play').addEventListener('click', () => {
      if (!st.playing && st.shown >= st.frames.length - 1) st.playT = 0;
      st.playing = !st.playing;
      $('play').textContent = st.playing ? 'pause' : 'play';
    });
    $('speed').addEventListener('change', () => { st.speed = Number($('speed').value) || 1; });
    seek.addEventListener('input', () => {
      const i = Number(seek.value);
      if (st.frames[i]) { st.playT = st.frames[i].t; show(i, rec.end); }
    });
    st.lastTick = performance.now();
    setInterval(() => {
      const now = performance.now();
      const dt = (now - st.lastTick) / 1000;
      st.lastTick = now;
      if (!st.playing || st.frames.length === 0) return;
      st.playT += dt * st.speed;
      let i = indexAt(st.playT);
      if (i >= st.frames.length - 1) {
        i = st.frames.length - 1;
        st.playing = false;
        $('play').textContent = 'play';
      }
      seek.value = i;
      show(i, rec.end);
    }, 50);
    show(0, rec.end);
  }
  function show(i, end) {
    render(i);
    if (i >= st.frames.length - 1) showEnd(end); else hideEnd();
  }
  function indexAt(t) {
    let lo = 0, hi = st.frames.length - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (st.frames[mid].t <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  // ---- drawing ----
  function reset() {
    st.truePts = []; st.estPts = []; st.xte = []; st.mocap = null; st.estimate = null; st.hidden = [];
    wpGroup.replaceChildren();
    sightsGroup.replaceChildren();
    othersGroup.replaceChildren();
    others.clear();
    $('events').replaceChildren();
    st.shown = -1;
  }
  // another robot: its body in its colour, its name and its trail
  function other(name) {
    let o = others.get(name);
    if (o) return o;
    const colour = ROBOT_COLOURS[others.size % ROBOT_COLOURS.length];
    const trail = el('polyline', { class: 'other-trail', fill: 'none', stroke: colour, 'stroke-width': 1.5, 'vector-effect': 'non-scaling-stroke', points: '' });
    const body = el('g', { class: 'other-robot', 'data-name': name });
    body.appendChild(el('circle', { r: 0.0485, fill: colour, 'fill-opacity': 0.85, stroke: 'white', 'stroke-width': 1.5, 'vector-effect': 'non-scaling-stroke' }));
    body.appendChild(el('polygon', { points: '0.045,0 0.005,0.025 0.005,-0.025', fill: 'white' }));
    const label = el('text', { class: 'robot-name', 'font-size': 0.06, fill: colour, transform: 'scale(1 -1)', x: 0.06, y: -0.06 });
    label.textContent = name;
    const at = el('g', {});
    at.append(body, label);
    // its firmware's estimate: a ring in its colour
    const estimate = el('circle', { class: 'other-estimate', 'data-name': name, r: 0.02, fill: 'none', stroke: colour, 'stroke-width': 2, 'vector-effect': 'non-scaling-stroke', visibility: 'hidden' });
    othersGroup.append(trail, estimate, at);
    o = { trail, body, at, estimate, pts: [], hidden: [] };
    others.set(name, o);
    return o;
  }
  function apply(f) {
    st.truePts.push(f.pose[0].toFixed(3) + ',' + f.pose[1].toFixed(3));
    if (f.others) for (const r of f.others) {
      const o = other(r.name);
      o.pts.push(r.pose[0].toFixed(3) + ',' + r.pose[1].toFixed(3));
      o.pose = r.pose;
      o.est = r.estimate || null;
      o.mocap = r.mocap || null;
      o.hidden = r.hidden || [];
    }
    st.hidden = f.hidden || [];
    if (f.estimate) {
      st.estimate = f.estimate;
      st.estPts.push(f.estimate[0].toFixed(3) + ',' + f.estimate[1].toFixed(3));
    }
    if (f.waypoints) for (const w of f.waypoints) wpGroup.appendChild(el('circle', { cx: w[0], cy: w[1], r: 0.018, stroke: 'white', 'stroke-width': 0.5, 'vector-effect': 'non-scaling-stroke' }));
    if (f.mocap) st.mocap = f.mocap;
    if (f.cross_track_m != null) st.xte.push([f.t, f.cross_track_m]);
    const list = $('events');
    const add = (text) => {
      const li = document.createElement('li');
      const t = document.createElement('span');
      t.className = 't';
      t.textContent = f.t.toFixed(3) + ' ';
      li.append(t, text);
      list.appendChild(li);
    };
    if (f.events) for (const e of f.events) add(e);
    if (f.events_dropped) add('… ' + f.events_dropped + ' more events (see trace.jsonl)');
    while (list.childElementCount > MAX_EVENTS_SHOWN) list.firstElementChild.remove();
  }
  function render(i) {
    if (i < 0 || !st.frames[i]) return;
    if (i < st.shown) reset();
    const grew = i > st.shown;
    for (let k = st.shown + 1; k <= i; k++) apply(st.frames[k]);
    st.shown = i;
    const f = st.frames[i];
    const [x, y, th] = f.pose;
    robot.setAttribute('transform', `translate(${x.toFixed(4)} ${y.toFixed(4)}) rotate(${(th * 180 / Math.PI).toFixed(2)})`);
    robot.dataset.x = x.toFixed(4);
    robot.dataset.y = y.toFixed(4);
    robot.dataset.t = f.t.toFixed(3);
    robot.setAttribute('visibility', 'visible');
    trueTrail.setAttribute('points', st.truePts.join(' '));
    for (const o of others.values()) {
      const [ox, oy, oth] = o.pose;
      o.at.setAttribute('transform', `translate(${ox.toFixed(4)} ${oy.toFixed(4)})`);
      o.body.setAttribute('transform', `rotate(${(oth * 180 / Math.PI).toFixed(2)})`);
      o.trail.setAttribute('points', o.pts.join(' '));
      // untracked by the mocap (hidden, off the platform): drawn faint
      o.body.dataset.mocap = o.mocap || '';
      o.body.setAttribute('opacity', o.mocap && o.mocap !== 'tracked' ? 0.35 : 1);
      if (o.est) {
        o.estimate.setAttribute('cx', o.est[0]);
        o.estimate.setAttribute('cy', o.est[1]);
        o.estimate.setAttribute('visibility', 'visible');
      } else o.estimate.setAttribute('visibility', 'hidden');
    }
    drawSights(f);
    if (f.robot) robot.dataset.name = f.robot;
    estTrail.setAttribute('points', st.estPts.join(' '));
    if (st.estimate) {
      estMarker.setAttribute('cx', st.estimate[0]);
      estMarker.setAttribute('cy', st.estimate[1]);
      estMarker.setAttribute('visibility', 'visible');
      const err = Math.hypot(st.estimate[0] - x, st.estimate[1] - y);
      $('estimate-error').textContent = err.toFixed(3) + ' m off';
    } else {
      estMarker.setAttribute('visibility', 'hidden');
      $('estimate-error').textContent = '–';
    }
    $('time').textContent = f.t.toFixed(2) + ' s';
    $('fed').textContent = f.fed + ' / ' + st.scene.route_points;
    const m = $('mocap-state');
    m.dataset.state = st.mocap || '';
    m.textContent = st.mocap || '–';
    $('xte').textContent = f.cross_track_m != null ? f.cross_track_m.toFixed(3) + ' m' : '–';
    plot();
    if (grew) { const list = $('events'); list.scrollTop = list.scrollHeight; }
  }
  // each hidden line of sight, from the robot to the camera it is hidden from
  function drawSights(f) {
    const cams = st.scene.cameras || [];
    const lines = [];
    const add = (name, pose, hidden) => {
      for (const h of hidden) {
        const c = cams[h.camera];
        if (!c) continue;
        lines.push(el('line', { class: 'hidden-sight', 'data-robot': name, 'data-by': h.by, x1: pose[0], y1: pose[1], x2: c[0], y2: c[1], 'vector-effect': 'non-scaling-stroke' }));
      }
    };
    add(f.robot || '', f.pose, st.hidden);
    for (const [name, o] of others) add(name, o.pose, o.hidden);
    sightsGroup.replaceChildren(...lines);
  }
  function plot() {
    const pts = st.xte;
    const limit = st.scene.max_cross_track_m;
    let ymax = 0.05;
    for (const p of pts) ymax = Math.max(ymax, p[1] * 1.1);
    if (limit != null) ymax = Math.max(ymax, limit * 1.2);
    const tmax = Math.max(1, pts.length ? pts[pts.length - 1][0] : 1);
    const step = Math.max(1, Math.ceil(pts.length / MAX_PLOT_POINTS));
    const out = [];
    for (let k = 0; k < pts.length; k += step) {
      out.push((pts[k][0] / tmax * 400).toFixed(1) + ',' + (130 - pts[k][1] / ymax * 125).toFixed(1));
    }
    $('xte-line').setAttribute('points', out.join(' '));
    if (limit != null) {
      const y = (130 - limit / ymax * 125).toFixed(1);
      $('xte-limit').setAttribute('y1', y);
      $('xte-limit').setAttribute('y2', y);
    }
    $('xte-max').textContent = ymax.toFixed(3) + ' m';
    $('xte-tmax').textContent = tmax.toFixed(1) + ' s';
  }
  function showEnd(end) {
    if (!end) return;
    st.end = end;
    const v = $('verdict');
    v.className = 'verdict ' + (end.passed ? 'ok' : 'bad');
    v.dataset.verdict = end.verdict;
    v.replaceChildren();
    const b = document.createElement('b');
    b.textContent = end.verdict.toUpperCase();
    v.append(b, ` at t = ${end.at_s.toFixed(1)} s — ${end.cause}`);
    const w = $('warnings');
    w.replaceChildren(...(end.warnings || []).map((text) => {
      const li = document.createElement('li');
      li.textContent = text;
      return li;
    }));
    w.hidden = w.children.length === 0;
    if (st.scene.mode === 'replay' && end.report) {
      const a = document.createElement('a');
      a.href = 'report.html';
      a.textContent = ' report';
      v.append(' ', a);
    }
  }
  function hideEnd() {
    const v = $('verdict');
    if (!v.dataset.verdict) return;
    v.className = 'verdict pending';
    v.dataset.verdict = '';
    v.textContent = 'replaying…';
    $('warnings').replaceChildren();
    $('warnings').hidden = true;
  }

  main().catch((e) => status('error: ' + e));
})();
