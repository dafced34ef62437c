// The page around the 3-D view: the flight's summary and the state at the current time, the
// depth image of the current round with its candidates projected into it, the legend, the
// layer switches, and the timeline (play / pause, scrub, rounds' statuses, markers).

import { KIND_COLORS, KIND_LABELS, STATUS_COLORS, speedGradientCss } from './colors.js';

const CSS = `
html, body { margin: 0; height: 100%; overflow: hidden; font: 12px/1.3 system-ui, sans-serif;
  color: #1d1d1f; background: #dfe5ec; }
#arcnav-replay { position: fixed; inset: 0; display: flex; flex-direction: column; }
#arcnav-view { position: relative; flex: 1; min-height: 0; }
#arcnav-view canvas { display: block; width: 100%; height: 100%; }
.arcnav-labels { position: absolute; inset: 0; z-index: 1; }
.arcnav-label { font-size: 11px; padding: 1px 4px; border-radius: 3px; white-space: nowrap;
  background: rgba(255,255,255,0.8); color: #222; pointer-events: none;
  transform: translateY(-14px); }
.arcnav-label-bad { background: #d62728; color: #fff; }
.arcnav-label-warn { background: #ff7f0e; color: #fff; }
.arcnav-panel { position: absolute; z-index: 2; background: rgba(255,255,255,0.88);
  border-radius: 6px; padding: 6px 8px; box-shadow: 0 1px 4px rgba(0,0,0,0.2); }
#arcnav-info { left: 10px; top: 10px; max-width: 330px; }
#arcnav-info h1 { font-size: 13px; margin: 0 0 3px; }
#arcnav-info table { border-collapse: collapse; }
#arcnav-info td { padding: 0 8px 0 0; vertical-align: top; }
#arcnav-info td:first-child { color: #555; }
#arcnav-depth { right: 10px; top: 10px; }
#arcnav-depth .frame { position: relative; width: 265px; height: 150px; background: #000; }
#arcnav-depth img { display: block; width: 100%; height: 100%; image-rendering: pixelated; }
#arcnav-depth svg { position: absolute; inset: 0; width: 100%; height: 100%; }
#arcnav-depth .caption { margin-top: 3px; color: #444; font-size: 11px; max-width: 265px; }
#arcnav-legend { right: 10px; bottom: 10px; }
#arcnav-legend .swatch { display: inline-block; width: 16px; height: 4px; margin: 0 4px 2px 0;
  vertical-align: middle; }
#arcnav-legend .bar { height: 8px; width: 200px; margin: 3px 0 1px; }
#arcnav-legend .scale { display: flex; justify-content: space-between; width: 200px; color: #444; }
#arcnav-layers { left: 10px; bottom: 10px; }
#arcnav-layers label { display: block; white-space: nowrap; }
#arcnav-timeline { display: flex; align-items: center; gap: 8px; padding: 6px 10px;
  background: #f7f7f9; border-top: 1px solid #c8ccd2; }
#arcnav-timeline button { min-width: 64px; }
#arcnav-track { flex: 1; position: relative; }
#arcnav-strip { display: block; width: 100%; height: 10px; cursor: pointer; }
#arcnav-slider { width: 100%; margin: 2px 0 0; }
#arcnav-clock { font-variant-numeric: tabular-nums; min-width: 120px; text-align: right; }
#arcnav-error { position: absolute; left: 50%; top: 40%; transform: translate(-50%, -50%);
  background: #fff; border: 2px solid #d62728; padding: 12px 16px; border-radius: 6px;
  max-width: 600px; }
`;

function el(tag, attrs = {}, children = []) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'text') e.textContent = v;
    else if (k === 'style') e.style.cssText = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

const fmt = (x, digits = 2) => (Number.isFinite(x) ? x.toFixed(digits) : '–');

/** Shows an error over the page (no WebGL, bad data). */
export function showError(doc, message) {
  let root = doc.getElementById('arcnav-replay');
  if (!root) {
    root = el('div', { id: 'arcnav-replay' });
    doc.body.append(root);
  }
  root.append(el('div', { id: 'arcnav-error', text: `This replay cannot be shown: ${message}` }));
}

export class Ui {
  constructor(doc, replay) {
    this.replay = replay;
    const meta = replay.meta;
    doc.head.append(el('style', { text: CSS }));
    this.view = el('div', { id: 'arcnav-view' });
    this.root = el('div', { id: 'arcnav-replay' }, [this.view]);
    doc.body.append(this.root);

    // Summary and state.
    const res = meta.result;
    this.state = el('table');
    this.view.append(
      el('div', { id: 'arcnav-info', class: 'arcnav-panel' }, [
        el('h1', { text: meta.title }),
        el('div', {
          text:
            `path ${fmt(res.path_length_m, 1)} m, mean ${fmt(res.mean_speed_mps)} m/s, ` +
            `max ${fmt(res.max_speed_mps)} m/s, min clearance ${fmt(res.min_clearance_m)} m` +
            (res.failure_mode ? `, ${res.failure_mode}` : ''),
        }),
        this.state,
      ]),
    );
    this.rows = {};
    for (const [key, name] of [
      ['t', 'time'],
      ['speed', 'speed'],
      ['clearance', 'clearance'],
      ['round', 'round'],
      ['status', 'status'],
      ['feasible', 'feasible'],
    ]) {
      const value = el('td', { id: `arcnav-state-${key}` });
      this.rows[key] = value;
      this.state.append(el('tr', {}, [el('td', { text: name }), value]));
    }

    // Depth image of the current round, its candidates drawn over it.
    const cam = meta.camera;
    this.depthImage = el('img', { alt: 'depth image' });
    this.depthSvg = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
    this.depthSvg.setAttribute('viewBox', `0 0 ${cam.width_px} ${cam.height_px}`);
    this.depthSvg.setAttribute('preserveAspectRatio', 'none');
    this.depthCaption = el('div', { class: 'caption' });
    this.view.append(
      el('div', { id: 'arcnav-depth', class: 'arcnav-panel' }, [
        el('div', { class: 'frame' }, [this.depthImage, this.depthSvg]),
        this.depthCaption,
      ]),
    );
    this.depthUrls = new Map();
    this.shownDepth = null;

    // Legend.
    const kinds = el('div');
    for (const k of ['infeasible', 'feasible', 'chosen', 'stop', 'path']) {
      kinds.append(
        el('div', {}, [
          el('span', { class: 'swatch', style: `background:${KIND_COLORS[k]}` }),
          KIND_LABELS[k],
        ]),
      );
    }
    const vmax = Math.max(0.1, meta.speed_max_mps);
    this.view.append(
      el('div', { id: 'arcnav-legend', class: 'arcnav-panel' }, [
        kinds,
        el('div', { text: 'speed (solid: flown, dashed: reference)', style: 'margin-top:4px' }),
        el('div', { class: 'bar', style: `background:${speedGradientCss()}` }),
        el('div', { class: 'scale' }, [
          el('span', { text: '0' }),
          el('span', { text: `${fmt(vmax, 1)} m/s` }),
        ]),
      ]),
    );

    // Layers.
    this.layers = el('div', { id: 'arcnav-layers', class: 'arcnav-panel' });
    this.view.append(this.layers);

    // Timeline.
    this.play = el('button', { id: 'arcnav-play', text: 'Play', title: 'space' });
    this.rate = el('select', { id: 'arcnav-rate', title: 'playback speed' });
    for (const r of [0.25, 0.5, 1, 2, 4]) {
      const o = el('option', { value: String(r), text: `${r}×` });
      if (r === 1) o.selected = true;
      this.rate.append(o);
    }
    this.prev = el('button', { id: 'arcnav-prev', text: '◀ round', title: 'left arrow' });
    this.next = el('button', { id: 'arcnav-next', text: 'round ▶', title: 'right arrow' });
    this.strip = el('canvas', { id: 'arcnav-strip', height: 10, width: 1000 });
    this.slider = el('input', {
      id: 'arcnav-slider',
      type: 'range',
      min: '0',
      max: String(replay.duration),
      step: '0.01',
      value: '0',
      'aria-label': 'time',
    });
    this.clock = el('span', { id: 'arcnav-clock' });
    this.follow = el('select', { id: 'arcnav-follow', title: 'camera' });
    for (const [v, t] of [
      ['free', 'free camera'],
      ['follow', 'follow camera'],
      ['chase', 'chase camera'],
    ]) {
      this.follow.append(el('option', { value: v, text: t }));
    }
    this.overview = el('button', { id: 'arcnav-overview', text: 'Overview' });
    this.root.append(
      el('div', { id: 'arcnav-timeline' }, [
        this.play,
        this.rate,
        this.prev,
        this.next,
        el('div', { id: 'arcnav-track' }, [this.strip, this.slider]),
        this.clock,
        this.follow,
        this.overview,
      ]),
    );
  }

  addLayer(name, text, checked, onChange) {
    const box = el('input', { type: 'checkbox', id: `arcnav-layer-${name}` });
    box.checked = checked;
    box.addEventListener('change', () => onChange(box.checked));
    this.layers.append(el('label', {}, [box, ` ${text}`]));
    return box;
  }

  addCut(z, zmax, enabled, onChange) {
    const box = el('input', { type: 'checkbox', id: 'arcnav-layer-cut' });
    box.checked = enabled;
    const range = el('input', {
      type: 'range',
      id: 'arcnav-cut-z',
      min: '0',
      max: String(Math.max(zmax, z + 1)),
      step: '0.1',
      value: String(z),
      style: 'width:90px;vertical-align:middle',
    });
    const value = el('span', { text: ` ${fmt(z, 1)} m` });
    const changed = () => {
      value.textContent = ` ${fmt(Number(range.value), 1)} m`;
      onChange(box.checked, Number(range.value));
    };
    box.addEventListener('change', changed);
    range.addEventListener('input', changed);
    this.layers.append(el('label', {}, [box, ' cut above z ', range, value]));
  }

  /** The rounds' statuses and the markers along the timeline. */
  drawStrip() {
    const r = this.replay;
    const w = this.strip.clientWidth || 1000;
    this.strip.width = w;
    const ctx = this.strip.getContext('2d');
    ctx.clearRect(0, 0, w, 10);
    ctx.fillStyle = '#e3e6ea';
    ctx.fillRect(0, 0, w, 10);
    const x = (t) => (r.duration > 0 ? (t / r.duration) * w : 0);
    for (let k = 0; k < r.rounds; ++k) {
      const round = r.round(k);
      const c = STATUS_COLORS[round.status];
      if (!c) continue;
      ctx.fillStyle = c;
      const t1 = k + 1 < r.rounds ? r.round(k + 1).t : r.duration;
      ctx.fillRect(x(round.t), 0, Math.max(1, x(t1) - x(round.t)), 10);
    }
    const meta = r.meta;
    if (meta.closest) {
      ctx.fillStyle = '#ff7f0e';
      ctx.fillRect(x(meta.closest.t_s) - 1.5, 0, 3, 10);
    }
    if (meta.collision) {
      ctx.fillStyle = '#000';
      ctx.fillRect(x(meta.collision.t_s) - 2, 0, 4, 10);
    }
  }

  /** The state at time t (sample s, round k). */
  update(s, k) {
    const r = this.replay;
    this.slider.value = String(s.t);
    this.clock.textContent = `${fmt(s.t, 2)} / ${fmt(r.duration, 2)} s`;
    this.rows.t.textContent = `${fmt(s.t, 2)} s`;
    this.rows.speed.textContent = `${fmt(s.speed)} m/s (reference ${fmt(Math.hypot(...s.vRef))})`;
    this.rows.clearance.textContent = `${fmt(s.clearance)} m`;
    if (k >= 0) {
      const round = r.round(k);
      this.rows.round.textContent = `${k + 1} of ${r.rounds} at ${fmt(round.t, 2)} s`;
      this.rows.status.textContent =
        round.status.replace(/_/g, ' ') + (round.note ? ` (${round.note})` : '');
      this.rows.feasible.textContent = `${round.feasible} of ${round.evaluated}`;
      this.showDepth(round);
    } else {
      this.rows.round.textContent = '–';
      this.rows.status.textContent = '–';
      this.rows.feasible.textContent = '–';
      this.showDepth(null);
    }
  }

  depthUrl(d) {
    if (!this.depthUrls.has(d)) {
      const blob = new Blob([this.replay.depth(d).png], { type: 'image/png' });
      this.depthUrls.set(d, URL.createObjectURL(blob));
    }
    return this.depthUrls.get(d);
  }

  showDepth(round) {
    const key = round ? round.index : -1;
    if (this.shownDepth === key) return;
    this.shownDepth = key;
    this.depthSvg.replaceChildren();
    if (!round || round.depth < 0) {
      this.depthImage.removeAttribute('src');
      this.depthCaption.textContent = 'no depth image yet';
      return;
    }
    this.depthImage.src = this.depthUrl(round.depth);
    // The round's candidates seen from the camera of its depth frame, in full-size pixels.
    const d = this.replay.depth(round.depth);
    const cam = this.replay.meta.camera;
    const R = d.R_WC;
    const project = (x, y, z) => {
      const q = [x - d.p_WC[0], y - d.p_WC[1], z - d.p_WC[2]];
      // p_C = R_WCᵀ (p_W − p_WC)
      const c0 = R[0] * q[0] + R[3] * q[1] + R[6] * q[2];
      const c1 = R[1] * q[0] + R[4] * q[1] + R[7] * q[2];
      const c2 = R[2] * q[0] + R[5] * q[1] + R[8] * q[2];
      if (c2 < 0.1) return null;
      return [(cam.fx_px * c0) / c2 + cam.cx_px, (cam.fy_px * c1) / c2 + cam.cy_px];
    };
    const order = { unchecked: 0, infeasible: 1, path: 2, feasible: 3, stop: 4, chosen: 5 };
    const list = this.replay.candidates(round.index).sort((a, b) => order[a.kind] - order[b.kind]);
    const ns = 'http://www.w3.org/2000/svg';
    for (const c of list) {
      // A polyline per run of points in front of the camera.
      let run = [];
      const flush = () => {
        if (run.length >= 2) {
          const line = document.createElementNS(ns, 'polyline');
          line.setAttribute(
            'points',
            run.map((p) => `${p[0].toFixed(1)},${p[1].toFixed(1)}`).join(' '),
          );
          line.setAttribute('fill', 'none');
          line.setAttribute('stroke', KIND_COLORS[c.kind]);
          line.setAttribute('stroke-width', '2.5');
          this.depthSvg.append(line);
        }
        run = [];
      };
      for (let i = 0; i < c.points.length / 3; ++i) {
        const uv = project(c.points[3 * i], c.points[3 * i + 1], c.points[3 * i + 2]);
        if (uv) run.push(uv);
        else flush();
      }
      flush();
    }
    const range = `${fmt(cam.min_range_m, 1)}–${fmt(cam.max_range_m, 0)} m`;
    this.depthCaption.textContent =
      `depth at ${fmt(d.t, 2)} s (${range}: ` + 'red near, blue far, black no return)';
  }
}
