// The hil-runner view: draws a run over the map, live (server-sent events) or recorded (the
// whole run fetched, played here with play, pause, speed and seek); several recorded runs
// overlaid, or their index to pick from. The map zooms, pans and follows the robot; the
// address's hash keeps the view (zoom, centre, follow, replay time, runs shown).
'use strict';
(function () {
  const NS = 'http://www.w3.org/2000/svg';
  const MAX_EVENTS_SHOWN = 1000;
  // a live run's events kept for its replay after the end (a recording lists 10 000 at most)
  const MAX_EVENTS_KEPT = 10000;
  const MAX_PLOT_POINTS = 1500;
  const MAX_ZOOM = 40;
  // Okabe and Ito's colour-blind-safe palette, each with a line style of its own
  // the scheme of track::PathStyle (planned, executed, estimated) and the limit's colour
  const C = { truth: '#0072b2', estimate: '#e69f00', route: '#555555', fed: '#009e73', limit: '#d55e00' };
  const RUN_STYLES = [
    { colour: '#0072b2', dash: '' }, { colour: '#d55e00', dash: '9 4' }, { colour: '#009e73', dash: '2 3' },
    { colour: '#cc79a7', dash: '10 3 2 3' }, { colour: '#56b4e9', dash: '5 5' }, { colour: '#e69f00', dash: '1 5' },
    { colour: '#000000', dash: '14 4' },
  ];
  const ROBOT_COLOURS = ['#0072b2', '#009e73', '#cc79a7', '#e69f00', '#56b4e9', '#d55e00', '#000000'];
  const $ = (id) => document.getElementById(id);
  const st = {
    scene: null, frames: [], shown: -1, end: null, dropped: 0,
    truePts: [], estPts: [], xte: [], mocap: null, estimate: null, hidden: [],
    playing: true, speed: 1, playT: 0, lastTick: 0,
    recorded: false, // a replay: play, pause, seek (also a live run once it ended)
    staticEvents: false, // the whole run's events listed at once (a recording)
    events: [], runs: [], reportHref: 'report.html', tmax: 0,
  };
  const view = { base: null, zoom: 1, cx: 0, cy: 0, follow: false };
  let svg, overlay, trueTrail, estTrail, robot, estMarker, wpGroup, othersGroup, sightsGroup, runsGroup;
  const others = new Map();

  function el(name, attrs) {
    const e = document.createElementNS(NS, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    return e;
  }
  function html(name, attrs, text) {
    const e = document.createElement(name);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text != null) e.textContent = text;
    return e;
  }
  function status(text) { $('status').textContent = text; }
  async function getJson(url) {
    const r = await fetch(url);
    if (!r.ok) throw new Error(url + ': ' + (await r.text()));
    return r.json();
  }

  // ---- the hash: z=ZOOM&c=X,Y (metres)&f=1&t=SECONDS&runs=0,1 ----
  function readHash() {
    const h = {};
    for (const part of location.hash.replace(/^#/, '').split('&')) {
      const [k, v] = part.split('=');
      if (k) h[k] = decodeURIComponent(v || '');
    }
    return h;
  }
  let hashTimer = null;
  function writeHash() {
    if (hashTimer) return;
    hashTimer = setTimeout(() => {
      hashTimer = null;
      const parts = [];
      if (st.runs.length) parts.push('runs=' + st.runs.map((r) => r.id).join(','));
      if (view.base) {
        const [mx, my] = toMetres(view.cx, view.cy);
        parts.push('z=' + view.zoom.toFixed(2), 'c=' + mx.toFixed(3) + ',' + my.toFixed(3));
      }
      if (view.follow) parts.push('f=1');
      if (st.recorded) parts.push('t=' + st.playT.toFixed(2));
      history.replaceState(null, '', '#' + parts.join('&'));
    }, 200);
  }

  async function main() {
    const scene = await getJson('api/scene');
    if (scene.mode === 'runs') return runsPage(scene);
    st.runs = [];
    await start(scene);
    if (scene.mode === 'replay') {
      const rec = await getJson('api/recording');
      replay(rec);
    } else live();
  }

  // ---- several runs: the index, or an overlay ----
  async function runsPage(scene) {
    const index = await getJson('api/runs');
    $('title').textContent = index.title;
    document.title = index.title + ' · hil-runner view';
    const picked = (readHash().runs || '').split(',').filter((s) => s !== '').map(Number)
      .filter((id) => index.runs[id]);
    const ids = picked.length ? picked : (index.mode === 'overlay' ? index.runs.map((r) => r.id) : []);
    window.addEventListener('hashchange', () => {
      const now = (readHash().runs || '');
      if (now !== ids.join(',')) location.reload();
    });
    if (!ids.length) return showIndex(index);
    if (index.mode === 'index') { $('all-runs').hidden = false; $('all-runs').href = '#'; }
    st.runs = ids.map((id, k) => ({ id, row: index.runs[id], style: RUN_STYLES[k % RUN_STYLES.length] }));
    const first = st.runs[0].id;
    const sceneOfFirst = await getJson(`api/runs/${first}/scene`);
    st.reportHref = `api/runs/${first}/report.html`;
    await start(sceneOfFirst);
    $('title').textContent = st.runs.length > 1 ? index.title + ': ' + st.runs.map((r) => r.row.name).join(' · ') : sceneOfFirst.title;
    const recs = await Promise.all(st.runs.map((r) => getJson(`api/runs/${r.id}/recording`)));
    st.runs.forEach((r, k) => { r.frames = recs[k].frames; r.end = recs[k].end; });
    addRunPaths();
    replay(recs[0]);
  }
  function showIndex(index) {
    $('page').hidden = true;
    $('index').hidden = false;
    status(index.runs.length + ' runs');
    const body = $('runs').tBodies[0];
    const rows = index.runs.map((r) => {
      const tr = html('tr', { 'data-id': r.id });
      const pick = html('input', { type: 'checkbox', 'aria-label': 'pick ' + r.name });
      pick.addEventListener('change', countPicked);
      const td = html('td');
      td.append(pick);
      const open = html('a', { href: '#runs=' + r.id }, r.name);
      const name = html('td');
      name.append(open);
      tr.append(td, name,
        html('td', { class: r.passed ? 'passed' : 'failed' }, r.verdict),
        html('td', {}, r.scenario), html('td', {}, r.firmware), html('td', {}, r.clock), html('td', {}, r.date),
        html('td', {}, r.duration_s.toFixed(1)), html('td', {}, r.max_cross_track_m.toFixed(3)),
        html('td', {}, r.mean_cross_track_m.toFixed(3)), html('td', {}, String(r.lane_departures)),
        html('td', {}, String(r.warnings)));
      tr.run = r;
      return tr;
    });
    body.replaceChildren(...rows);
    for (const th of $('runs').querySelectorAll('th[data-key]')) {
      th.addEventListener('click', () => {
        const key = th.dataset.key;
        const asc = th.getAttribute('aria-sort') !== 'ascending';
        for (const o of $('runs').querySelectorAll('th')) o.removeAttribute('aria-sort');
        th.setAttribute('aria-sort', asc ? 'ascending' : 'descending');
        const sorted = [...body.rows].sort((a, b) => {
          const x = a.run[key], y = b.run[key];
          const c = th.dataset.type === 'number' ? x - y : String(x).localeCompare(String(y));
          return asc ? c : -c;
        });
        body.replaceChildren(...sorted);
      });
    }
    $('overlay-runs').addEventListener('click', () => {
      const ids = [...body.rows].filter((tr) => tr.cells[0].firstChild.checked).map((tr) => tr.dataset.id);
      location.hash = 'runs=' + ids.join(',');
    });
    function countPicked() {
      const n = [...body.rows].filter((tr) => tr.cells[0].firstChild.checked).length;
      $('overlay-runs').disabled = n < 2;
      $('overlay-runs').textContent = n < 2 ? 'overlay the runs picked (two or more)' : `overlay the ${n} runs picked`;
    }
    countPicked();
  }

  // ---- the scene: the map, the overlay, the legend, zoom and pan ----
  async function start(scene) {
    st.scene = scene;
    $('title').textContent = scene.title;
    document.title = scene.title + ' · hil-runner view';
    $('map').innerHTML = scene.svg;
    svg = $('map').querySelector('svg');
    const legendItems = takeMapLegend();
    const f = scene.frame;
    overlay = el('g', { id: 'overlay', transform: `matrix(${f.scale} 0 0 ${-f.scale} ${f.x0} ${f.y0})` });
    const routeArrows = el('g', { id: 'route-arrows', fill: C.route });
    for (const a of routeArrowsAlong(scene.route || [], 0.3)) {
      routeArrows.appendChild(el('polygon', { points: '0.035,0 -0.02,0.022 -0.008,0 -0.02,-0.022', transform: `translate(${a[0].toFixed(3)} ${a[1].toFixed(3)}) rotate(${a[2].toFixed(1)})` }));
    }
    wpGroup = el('g', { id: 'waypoints', fill: C.fed });
    runsGroup = el('g', { id: 'runs-paths' });
    trueTrail = el('polyline', { id: 'true-trail', class: 'run-path', fill: 'none', stroke: C.truth, 'stroke-width': 2.5, 'vector-effect': 'non-scaling-stroke', points: '' });
    estTrail = el('polyline', { id: 'estimate-trail', fill: 'none', stroke: C.estimate, 'stroke-width': 2, 'stroke-dasharray': '7 4', 'vector-effect': 'non-scaling-stroke', points: '' });
    // the estimate: an arrow along its heading, orange with a dark outline
    estMarker = el('g', { id: 'estimate', visibility: 'hidden' });
    estMarker.appendChild(el('polygon', { points: '0.075,0 -0.035,0.04 -0.012,0 -0.035,-0.04', fill: C.estimate, stroke: '#222', 'stroke-width': 1, 'vector-effect': 'non-scaling-stroke' }));
    robot = el('g', { id: 'robot', visibility: 'hidden' });
    robot.appendChild(el('circle', { r: 0.0485, fill: '#111', 'fill-opacity': 0.85, stroke: 'white', 'stroke-width': 1.5, 'vector-effect': 'non-scaling-stroke' }));
    robot.appendChild(el('polygon', { class: 'heading', points: '0.1,0 0.01,0.035 0.025,0 0.01,-0.035', fill: '#ffd000', stroke: '#111', 'stroke-width': 1, 'vector-effect': 'non-scaling-stroke' }));
    othersGroup = el('g', { id: 'others' });
    // lines of sight to a robot's markers that another robot hides: to the camera, dashed
    sightsGroup = el('g', { id: 'hidden-sights', stroke: '#d55e00', 'stroke-width': 1.5, 'stroke-dasharray': '3 3' });
    overlay.append(routeArrows, wpGroup, sightsGroup, othersGroup, runsGroup, trueTrail, estTrail, estMarker, robot);
    svg.appendChild(overlay);
    buildLegend(legendItems);
    setUpMap();
  }
  // the map's own legend leaves the drawing (cropped off) for the page's one legend
  function takeMapLegend() {
    const items = [];
    const g = svg.querySelector('g.legend');
    const vb = svg.viewBox.baseVal;
    let width = vb.width;
    if (g) {
      const m = /translate\(([-\d.]+)/.exec(g.getAttribute('transform') || '');
      if (m) width = Number(m[1]);
      for (const item of g.children) {
        if (item.tagName !== 'g') continue;
        const label = item.querySelector('text');
        if (!label || /route/.test(label.textContent)) continue;
        const icon = [...item.children].filter((c) => c.tagName !== 'text').map((c) => c.outerHTML).join('');
        items.push({ icon, label: label.textContent });
      }
      g.remove();
    }
    for (const t of svg.querySelectorAll('text.title')) t.remove();
    svg.removeAttribute('width');
    svg.removeAttribute('height');
    view.base = { x: 0, y: 0, w: width, h: vb.height };
    return items;
  }
  function swatch(inner) {
    const s = el('svg', { width: 30, height: 16, viewBox: '0 -8 30 16', 'aria-hidden': 'true' });
    s.innerHTML = inner;
    return s;
  }
  function legendLine(colour, dash, width) {
    return `<line x1="1" y1="0" x2="29" y2="0" stroke="${colour}" stroke-width="${width || 2.5}"${dash ? ` stroke-dasharray="${dash}"` : ''}/>`;
  }
  function buildLegend(mapItems) {
    const items = [];
    if (st.runs.length > 1) {
      for (const r of st.runs) items.push([legendLine(r.style.colour, r.style.dash), `${r.row.name}: ${r.row.verdict} (true path)`, 'run']);
    } else items.push([legendLine(C.truth, ''), 'true path', 'truth']);
    const overlaid = st.runs.length > 1;
    if (!overlaid) items.push([legendLine(C.estimate, '7 4', 2), "firmware's estimate", 'estimate']);
    items.push([legendLine(C.route, '1 4', 3) + `<polygon points="20,0 12,-5 14,0 12,5" fill="${C.route}"/>`, 'planned route and its direction', 'route']);
    items.push([`<circle cx="15" cy="0" r="4" fill="${C.fed}" stroke="white"/>`, 'waypoints fed', 'fed']);
    items.push(['<circle cx="12" cy="0" r="6" fill="#111"/><polygon points="27,0 13,-5 15,0 13,5" fill="#ffd000" stroke="#111"/>', 'robot and its heading', 'robot']);
    if (!overlaid) items.push([`<polygon points="24,0 6,-6 10,0 6,6" fill="${C.estimate}" stroke="#222"/>`, "estimate's heading", 'estimate-heading']);
    const list = $('legend');
    list.replaceChildren();
    for (const [icon, label, key] of items.concat(mapItems.map((m) => [`<g transform="translate(4 0)">${m.icon}</g>`, m.label, 'map']))) {
      const li = html('li', { 'data-key': key });
      li.append(swatch(icon), document.createTextNode(label));
      list.appendChild(li);
    }
    // the route (drawn in C.route by the map) dotted, as the legend shows it
    for (const p of svg.querySelectorAll('path, polyline')) {
      if (p.getAttribute('stroke') === C.route) {
        p.setAttribute('stroke-dasharray', '1 6');
        p.setAttribute('stroke-linecap', 'round');
        p.setAttribute('stroke-width', '3');
        p.classList.add('planned-route');
      }
    }
  }
  // chevrons every `every` metres along the route: [x, y, degrees]
  function routeArrowsAlong(pts, every) {
    const out = [];
    let next = every / 2;
    let along = 0;
    for (let k = 1; k < pts.length; k++) {
      const [x0, y0] = pts[k - 1], [x1, y1] = pts[k];
      const len = Math.hypot(x1 - x0, y1 - y0);
      while (len > 0 && next <= along + len) {
        const u = (next - along) / len;
        out.push([x0 + u * (x1 - x0), y0 + u * (y1 - y0), Math.atan2(y1 - y0, x1 - x0) * 180 / Math.PI]);
        next += every;
      }
      along += len;
    }
    return out;
  }
  function toPx(x, y) { const f = st.scene.frame; return [f.x0 + f.scale * x, f.y0 - f.scale * y]; }
  function toMetres(px, py) { const f = st.scene.frame; return [(px - f.x0) / f.scale, (f.y0 - py) / f.scale]; }
  function resetView() {
    view.zoom = 1;
    view.cx = view.base.x + view.base.w / 2;
    view.cy = view.base.y + view.base.h / 2;
  }
  function applyView() {
    const b = view.base;
    view.zoom = Math.min(MAX_ZOOM, Math.max(1, view.zoom));
    const w = b.w / view.zoom, h = b.h / view.zoom;
    view.cx = Math.min(b.x + b.w - w / 2, Math.max(b.x + w / 2, view.cx));
    view.cy = Math.min(b.y + b.h - h / 2, Math.max(b.y + h / 2, view.cy));
    svg.setAttribute('viewBox', `${(view.cx - w / 2).toFixed(2)} ${(view.cy - h / 2).toFixed(2)} ${w.toFixed(2)} ${h.toFixed(2)}`);
    svg.dataset.zoom = view.zoom.toFixed(3);
    drawScaleBar();
    $('follow').setAttribute('aria-pressed', String(view.follow));
    writeHash();
  }
  // a bar of a round number of metres, about a sixth of the map's width on screen
  function drawScaleBar() {
    const shown = svg.getBoundingClientRect().width;
    const vb = svg.viewBox.baseVal;
    if (!shown || !vb.width) return;
    // the drawing keeps its aspect: the smaller of the two fits decides the screen scale
    const pxPerUnit = Math.min(shown / vb.width, svg.getBoundingClientRect().height / vb.height);
    const pxPerMetre = pxPerUnit * st.scene.frame.scale;
    const metres = niceStep(shown / 6 / pxPerMetre, 1);
    $('scale-line').style.width = (metres * pxPerMetre).toFixed(1) + 'px';
    $('scale-label').textContent = (metres < 1 ? Math.round(metres * 100) + ' cm' : metres + ' m');
    $('scale-bar').dataset.metres = String(metres);
    $('scale-bar').dataset.pxPerMetre = pxPerMetre.toFixed(3);
  }
  // zoom by `factor` keeping the map point under (px, py) (map units) where it is
  function zoomAt(factor, px, py) {
    const z = Math.min(MAX_ZOOM, Math.max(1, view.zoom * factor));
    const k = view.zoom / z;
    if (px != null && !view.follow) {
      view.cx = px + (view.cx - px) * k;
      view.cy = py + (view.cy - py) * k;
    }
    view.zoom = z;
    applyView();
  }
  function mapPoint(clientX, clientY) {
    const m = svg.getScreenCTM();
    if (!m) return [view.cx, view.cy];
    const p = new DOMPoint(clientX, clientY).matrixTransform(m.inverse());
    return [p.x, p.y];
  }
  function pan(dx, dy) {
    view.follow = false;
    view.cx += dx;
    view.cy += dy;
    applyView();
  }
  function followRobot() {
    if (!view.follow || st.shown < 0) return;
    const f = st.frames[st.shown];
    [view.cx, view.cy] = toPx(f.pose[0], f.pose[1]);
    applyView();
  }
  function setUpMap() {
    resetView();
    const h = readHash();
    if (h.z) view.zoom = Number(h.z) || 1;
    if (h.c) {
      const [x, y] = h.c.split(',').map(Number);
      if (Number.isFinite(x) && Number.isFinite(y)) [view.cx, view.cy] = toPx(x, y);
    }
    view.follow = h.f === '1';
    applyView();
    svg.addEventListener('wheel', (e) => {
      e.preventDefault();
      const [px, py] = mapPoint(e.clientX, e.clientY);
      zoomAt(Math.exp(-e.deltaY * 0.0015), px, py);
    }, { passive: false });
    // one pointer drags, two pinch
    const down = new Map();
    let pinch = null;
    svg.addEventListener('pointerdown', (e) => {
      svg.setPointerCapture(e.pointerId);
      down.set(e.pointerId, [e.clientX, e.clientY]);
      svg.classList.add('dragging');
      if (down.size === 2) {
        const [a, b] = [...down.values()];
        pinch = { d: Math.hypot(a[0] - b[0], a[1] - b[1]), zoom: view.zoom };
      }
    });
    svg.addEventListener('pointermove', (e) => {
      const last = down.get(e.pointerId);
      if (!last) return;
      const now = [e.clientX, e.clientY];
      if (down.size === 1) {
        const [ax, ay] = mapPoint(last[0], last[1]);
        const [bx, by] = mapPoint(now[0], now[1]);
        pan(ax - bx, ay - by);
      }
      down.set(e.pointerId, now);
      if (down.size === 2 && pinch) {
        const [a, b] = [...down.values()];
        const d = Math.hypot(a[0] - b[0], a[1] - b[1]);
        const [px, py] = mapPoint((a[0] + b[0]) / 2, (a[1] + b[1]) / 2);
        zoomAt(pinch.zoom * d / Math.max(1, pinch.d) / view.zoom, px, py);
      }
    });
    const up = (e) => {
      down.delete(e.pointerId);
      if (down.size < 2) pinch = null;
      if (!down.size) svg.classList.remove('dragging');
    };
    svg.addEventListener('pointerup', up);
    svg.addEventListener('pointercancel', up);
    $('zoom-in').addEventListener('click', () => zoomAt(1.5));
    $('zoom-out').addEventListener('click', () => zoomAt(1 / 1.5));
    $('zoom-reset').addEventListener('click', () => { view.follow = false; resetView(); applyView(); });
    $('follow').addEventListener('click', toggleFollow);
    window.addEventListener('resize', drawScaleBar);
    document.addEventListener('keydown', onKey);
  }
  function toggleFollow() {
    view.follow = !view.follow;
    if (view.follow && view.zoom < 3) view.zoom = 3;
    applyView();
    followRobot();
  }
  function onKey(e) {
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    const tag = e.target && e.target.tagName;
    const field = tag === 'INPUT' || tag === 'SELECT' || tag === 'TEXTAREA';
    const w = view.base.w / view.zoom, h = view.base.h / view.zoom;
    switch (e.key) {
      case '+': case '=': zoomAt(1.5); break;
      case '-': case '_': zoomAt(1 / 1.5); break;
      case '0': view.follow = false; resetView(); applyView(); break;
      case 'f': case 'F': toggleFollow(); break;
      case 'ArrowLeft': if (field) return; pan(-w * 0.1, 0); break;
      case 'ArrowRight': if (field) return; pan(w * 0.1, 0); break;
      case 'ArrowUp': if (field) return; pan(0, -h * 0.1); break;
      case 'ArrowDown': if (field) return; pan(0, h * 0.1); break;
      case ' ':
        if (field || tag === 'BUTTON' || !st.recorded) return;
        togglePlay();
        break;
      default: return;
    }
    e.preventDefault();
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
      const end = JSON.parse(e.data);
      status('run over: replay it here');
      // the finished run, played here like a recording: its events listed whole
      st.staticEvents = true;
      listAllEvents(st.events, st.frames.reduce((n, f) => n + (f.events_dropped || 0), 0));
      setUpPlayer(end, false);
      showEnd(end);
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
  function replay(rec) {
    st.frames = rec.frames;
    st.events = rec.events || [];
    st.staticEvents = true;
    $('verdict').textContent = 'replaying…';
    listAllEvents(st.events, rec.events_dropped || 0);
    status('recorded run: ' + st.frames.length + ' frames');
    setUpPlayer(rec.end, true);
    const t = Number(readHash().t);
    if (Number.isFinite(t) && readHash().t != null) {
      st.playing = false;
      $('play').textContent = 'play';
      seekTime(t);
    } else show(0);
  }
  function setUpPlayer(end, playing) {
    st.recorded = true;
    st.end = end;
    document.body.classList.add('replay');
    st.playing = playing;
    st.tmax = Math.max(st.frames.length ? st.frames[st.frames.length - 1].t : 0,
      ...st.runs.map((r) => (r.frames && r.frames.length ? r.frames[r.frames.length - 1].t : 0)));
    st.playT = st.frames.length && !playing ? st.frames[st.shown >= 0 ? st.shown : 0].t : 0;
    const seek = $('seek');
    $('controls').hidden = false;
    $('play').textContent = st.playing ? 'pause' : 'play';
    seek.max = Math.max(0, st.frames.length - 1);
    seek.value = st.shown >= 0 ? st.shown : 0;
    $('seek-mid').textContent = (st.tmax / 2).toFixed(1) + ' s';
    $('seek-end').textContent = st.tmax.toFixed(1) + ' s';
    drawSeekTicks();
    $('play').addEventListener('click', togglePlay);
    $('speed').addEventListener('change', () => { st.speed = Number($('speed').value) || 1; });
    seek.addEventListener('input', () => {
      const i = Number(seek.value);
      // the bar's end is the end of the longest run shown
      if (st.frames[i]) { st.playT = i >= st.frames.length - 1 ? st.tmax : st.frames[i].t; show(i); }
    });
    st.lastTick = performance.now();
    setInterval(() => {
      const now = performance.now();
      const dt = (now - st.lastTick) / 1000;
      st.lastTick = now;
      if (!st.playing || st.frames.length === 0) return;
      // on to the end of the longest run shown
      st.playT += dt * st.speed;
      if (st.playT >= st.tmax) {
        st.playT = st.tmax;
        st.playing = false;
        $('play').textContent = 'play';
      }
      const i = indexAt(st.frames, st.playT);
      seek.value = i;
      show(i);
    }, 50);
  }
  function togglePlay() {
    if (!st.playing && st.playT >= st.tmax - 1e-9) st.playT = 0;
    st.playing = !st.playing;
    st.lastTick = performance.now();
    $('play').textContent = st.playing ? 'pause' : 'play';
  }
  // the replay to run time t (paused where it was paused)
  function seekTime(t) {
    if (!st.recorded || !st.frames.length) return;
    st.playT = Math.max(0, Math.min(t, st.tmax));
    const i = indexAt(st.frames, st.playT);
    $('seek').value = i;
    show(i);
  }
  function show(i) {
    render(i);
    if (i >= st.frames.length - 1) showEnd(st.end); else hideEnd();
  }
  function indexAt(frames, t) {
    let lo = 0, hi = frames.length - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (frames[mid].t <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  // ---- events ----
  function eventItem(e) {
    const li = html('li', { tabindex: '0', 'data-t': String(e.t), 'data-kind': e.kind });
    li.append(html('span', { class: 't' }, e.t.toFixed(3) + ' s '), html('span', { class: 'kind' }, e.kind.replace(/_/g, ' ')),
      (e.robot ? e.robot + ': ' : '') + e.text);
    const go = () => seekTime(e.t);
    li.addEventListener('click', go);
    li.addEventListener('keydown', (k) => { if (k.key === 'Enter') { k.preventDefault(); go(); } });
    return li;
  }
  function listAllEvents(events, dropped) {
    const items = events.map(eventItem);
    if (dropped) items.push(html('li', {}, '… ' + dropped + ' more events (see trace.jsonl)'));
    $('events').replaceChildren(...items);
  }
  function drawSeekTicks() {
    const ticks = $('seek-ticks');
    ticks.replaceChildren();
    if (!(st.tmax > 0)) return;
    for (const e of st.events.slice(0, 500)) {
      const i = html('i', { title: e.t.toFixed(2) + ' s: ' + e.text, 'data-t': String(e.t) });
      i.style.left = (100 * e.t / st.tmax).toFixed(2) + '%';
      i.addEventListener('click', () => seekTime(e.t));
      ticks.appendChild(i);
    }
  }
  function markPastEvents() {
    if (!st.staticEvents) return;
    const t = st.playT;
    for (const li of $('events').children) li.classList.toggle('future', Number(li.dataset.t) > t + 1e-9);
  }

  // ---- drawing ----
  function reset() {
    st.truePts = []; st.estPts = []; st.xte = []; st.mocap = null; st.estimate = null; st.hidden = [];
    wpGroup.replaceChildren();
    sightsGroup.replaceChildren();
    othersGroup.replaceChildren();
    others.clear();
    if (!st.staticEvents) { $('events').replaceChildren(); st.events = []; }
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
    body.appendChild(el('polygon', { points: '0.09,0 0.005,0.03 0.02,0 0.005,-0.03', fill: 'white', stroke: colour, 'stroke-width': 1, 'vector-effect': 'non-scaling-stroke' }));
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
    if (st.staticEvents) return;
    const list = $('events');
    if (f.events) for (const e of f.events) {
      if (st.events.length < MAX_EVENTS_KEPT) st.events.push(e);
      list.appendChild(eventItem(e));
    }
    if (f.events_dropped) list.appendChild(html('li', {}, '… ' + f.events_dropped + ' more events (see trace.jsonl)'));
    while (list.childElementCount > MAX_EVENTS_SHOWN) list.firstElementChild.remove();
  }
  function pose(g, p) {
    g.setAttribute('transform', `translate(${p[0].toFixed(4)} ${p[1].toFixed(4)}) rotate(${(p[2] * 180 / Math.PI).toFixed(2)})`);
  }
  function render(i) {
    if (i < 0 || !st.frames[i]) return;
    if (i < st.shown) reset();
    const grew = i > st.shown;
    for (let k = st.shown + 1; k <= i; k++) apply(st.frames[k]);
    st.shown = i;
    const f = st.frames[i];
    const [x, y] = f.pose;
    pose(robot, f.pose);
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
      pose(estMarker, st.estimate);
      estMarker.setAttribute('visibility', 'visible');
      const err = Math.hypot(st.estimate[0] - x, st.estimate[1] - y);
      $('estimate-error').textContent = err.toFixed(3) + ' m off';
    } else {
      estMarker.setAttribute('visibility', 'hidden');
      $('estimate-error').textContent = '–';
    }
    const t = st.recorded ? st.playT : f.t;
    $('time').textContent = f.t.toFixed(2) + ' s' + (st.recorded ? ' of ' + st.tmax.toFixed(1) + ' s' : '');
    $('time').dataset.t = String(t);
    $('fed').textContent = f.fed + ' / ' + st.scene.route_points;
    const m = $('mocap-state');
    m.dataset.state = st.mocap || '';
    m.textContent = st.mocap || '–';
    $('xte').textContent = f.cross_track_m != null ? f.cross_track_m.toFixed(3) + ' m' : '–';
    drawRuns(t);
    plot(t);
    markPastEvents();
    followRobot();
    if (st.recorded) writeHash();
    if (grew && !st.staticEvents) { const list = $('events'); list.scrollTop = list.scrollHeight; }
  }
  // each hidden line of sight, from the robot to the camera it is hidden from
  function drawSights(f) {
    const cams = st.scene.cameras || [];
    const lines = [];
    const add = (name, p, hidden) => {
      for (const h of hidden) {
        const c = cams[h.camera];
        if (!c) continue;
        lines.push(el('line', { class: 'hidden-sight', 'data-robot': name, 'data-by': h.by, x1: p[0], y1: p[1], x2: c[0], y2: c[1], 'vector-effect': 'non-scaling-stroke' }));
      }
    };
    add(f.robot || '', f.pose, st.hidden);
    for (const [name, o] of others) add(name, o.pose, o.hidden);
    sightsGroup.replaceChildren(...lines);
  }

  // ---- several runs overlaid: the others' paths and robots at the same run time ----
  function addRunPaths() {
    trueTrail.dataset.run = String(st.runs[0].id);
    // several runs: their true paths only (one run's estimate among them would mislead)
    if (st.runs.length > 1) { estTrail.style.display = 'none'; estMarker.style.display = 'none'; }
    const s0 = st.runs[0].style;
    trueTrail.setAttribute('stroke', s0.colour);
    if (s0.dash) trueTrail.setAttribute('stroke-dasharray', s0.dash);
    for (const r of st.runs) {
      r.xte = r.frames.filter((f) => f.cross_track_m != null).map((f) => [f.t, f.cross_track_m]);
    }
    for (const r of st.runs.slice(1)) {
      r.path = el('polyline', { class: 'run-path', 'data-run': String(r.id), fill: 'none', stroke: r.style.colour, 'stroke-width': 2.5, 'stroke-dasharray': r.style.dash, 'vector-effect': 'non-scaling-stroke', points: '' });
      r.marker = el('g', { class: 'run-robot', 'data-run': String(r.id) });
      r.marker.appendChild(el('polygon', { points: '0.08,0 -0.04,0.045 -0.015,0 -0.04,-0.045', fill: r.style.colour, stroke: 'white', 'stroke-width': 1.5, 'vector-effect': 'non-scaling-stroke' }));
      runsGroup.append(r.path, r.marker);
    }
  }
  function drawRuns(t) {
    for (const r of st.runs.slice(1)) {
      if (!r.frames.length) continue;
      const i = indexAt(r.frames, t);
      const pts = [];
      for (let k = 0; k <= i; k++) pts.push(r.frames[k].pose[0].toFixed(3) + ',' + r.frames[k].pose[1].toFixed(3));
      r.path.setAttribute('points', pts.join(' '));
      pose(r.marker, r.frames[i].pose);
    }
  }

  // ---- the cross-track plot: ticks, the max limit as a labelled line, a playhead ----
  function niceStep(span, count) {
    const raw = span / count;
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 2.5, 5, 10]) if (raw <= m * p) return m * p;
    return 10 * p;
  }
  function plot(t) {
    const box = $('xte-plot');
    const W = Math.max(200, box.clientWidth || 400), H = Math.max(120, box.clientHeight || 170);
    box.setAttribute('viewBox', `0 0 ${W} ${H}`);
    const L = 46, R = 10, T = 10, B = 24;
    const series = st.runs.length > 1 ? st.runs.map((r) => ({ pts: r.xte, style: r.style })) : [{ pts: st.recorded ? fullXte() : st.xte, style: { colour: C.truth, dash: '' } }];
    const limit = st.scene.max_cross_track_m;
    let ymax = 0.05;
    for (const s of series) for (const p of s.pts) ymax = Math.max(ymax, p[1] * 1.1);
    if (limit != null) ymax = Math.max(ymax, limit * 1.25);
    const tmax = st.recorded ? Math.max(1, st.tmax) : Math.max(1, st.xte.length ? st.xte[st.xte.length - 1][0] : 1);
    const X = (s) => L + (W - L - R) * s / tmax, Y = (v) => T + (H - T - B) * (1 - v / ymax);
    const parts = [`<rect x="${L}" y="${T}" width="${W - L - R}" height="${H - T - B}" fill="white" stroke="#bbb"/>`];
    const ys = niceStep(ymax, 4);
    for (let v = 0; v <= ymax + 1e-9; v += ys) {
      parts.push(`<line x1="${L - 4}" x2="${W - R}" y1="${Y(v).toFixed(1)}" y2="${Y(v).toFixed(1)}" stroke="#eee"/>`,
        `<text class="ytick" x="${L - 6}" y="${(Y(v) + 4).toFixed(1)}" text-anchor="end">${v.toFixed(ys < 0.01 ? 3 : 2)}</text>`);
    }
    const xs = niceStep(tmax, Math.max(2, Math.floor((W - L - R) / 70)));
    for (let s = 0; s <= tmax + 1e-9; s += xs) {
      parts.push(`<line x1="${X(s).toFixed(1)}" x2="${X(s).toFixed(1)}" y1="${H - B}" y2="${H - B + 4}" stroke="#666"/>`,
        `<text class="xtick" x="${X(s).toFixed(1)}" y="${H - B + 16}" text-anchor="middle">${+s.toFixed(2)}</text>`);
    }
    if (limit != null) {
      parts.push(`<line id="xte-limit" x1="${L}" x2="${W - R}" y1="${Y(limit).toFixed(1)}" y2="${Y(limit).toFixed(1)}" stroke="${C.limit}" stroke-width="1.5" stroke-dasharray="6 4"/>`,
        `<text id="xte-limit-label" x="${W - R - 4}" y="${(Y(limit) - 4).toFixed(1)}" text-anchor="end" style="fill:${C.limit}">max limit ${limit.toFixed(3)} m</text>`);
    }
    series.forEach((s, k) => {
      const step = Math.max(1, Math.ceil(s.pts.length / MAX_PLOT_POINTS));
      const all = [], played = [];
      for (let j = 0; j < s.pts.length; j += step) {
        const xy = X(s.pts[j][0]).toFixed(1) + ',' + Y(s.pts[j][1]).toFixed(1);
        all.push(xy);
        if (s.pts[j][0] <= t + 1e-9) played.push(xy);
      }
      const dash = s.style.dash ? ` stroke-dasharray="${s.style.dash}"` : '';
      if (st.recorded) parts.push(`<polyline class="xte-whole" points="${all.join(' ')}" fill="none" stroke="${s.style.colour}" stroke-opacity="0.3" stroke-width="1.5"${dash}/>`);
      parts.push(`<polyline ${k === 0 ? 'id="xte-line" ' : ''}class="xte-series" points="${played.join(' ')}" fill="none" stroke="${s.style.colour}" stroke-width="1.8"${dash}/>`);
    });
    // each event, a tick at the top of the plot at its time
    for (const e of st.events.slice(0, 500)) {
      if (e.t > tmax) continue;
      parts.push(`<line class="event-mark" x1="${X(e.t).toFixed(1)}" x2="${X(e.t).toFixed(1)}" y1="${T}" y2="${T + 8}" stroke="#555" stroke-width="1.5"><title>${e.t.toFixed(2)} s: ${escapeXml(e.text)}</title></line>`);
    }
    if (st.recorded) parts.push(`<line id="xte-playhead" x1="${X(t).toFixed(1)}" x2="${X(t).toFixed(1)}" y1="${T}" y2="${H - B}" stroke="#222" stroke-width="1.5"/>`);
    box.innerHTML = parts.join('');
    box.dataset.tmax = tmax.toFixed(3);
  }
  function escapeXml(text) {
    return String(text).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
  }
  let fullXteCache = null;
  function fullXte() {
    if (!fullXteCache || fullXteCache.n !== st.frames.length) {
      fullXteCache = { n: st.frames.length, pts: st.frames.filter((f) => f.cross_track_m != null).map((f) => [f.t, f.cross_track_m]) };
    }
    return fullXteCache.pts;
  }

  function showEnd(end) {
    if (!end) return;
    const v = $('verdict');
    if (v.dataset.verdict === end.verdict) return;
    v.className = 'verdict ' + (end.passed ? 'ok' : 'bad');
    v.dataset.verdict = end.verdict;
    v.replaceChildren();
    const b = document.createElement('b');
    b.textContent = end.verdict.toUpperCase();
    v.append(b, ` at t = ${end.at_s.toFixed(1)} s — ${end.cause}`);
    const w = $('warnings');
    w.replaceChildren(...(end.warnings || []).map((text) => html('li', {}, text)));
    w.hidden = w.children.length === 0;
    if (end.report) {
      const a = html('a', { id: 'report-link', href: st.reportHref }, 'report');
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

  main().catch((e) => status('error: ' + e.message));
})();
