// The arcnav replay page (docs/replay.md). Bundled by esbuild into one script that the
// arcnav CLI inlines, with the flight's data, into replay.html: no network, no other file.
//
// For tests, window.arcnavReplay exposes the state once the page is ready:
//   ready (bool), error (string or null), duration, time(), setTime(t), vehicle() -> [x,y,z],
//   round() -> index of the round shown (-1 before the first), rendered() -> frames drawn.

import { loadReplay } from './data.js';
import { Ui, showError } from './ui.js';
import { Viewer } from './viewer.js';

const api = { ready: false, error: null };
window.arcnavReplay = api;

function webglAvailable() {
  try {
    const c = document.createElement('canvas');
    return !!c.getContext('webgl2'); // three.js renders with WebGL 2 only
  } catch (e) {
    return false;
  }
}

async function start() {
  const replay = await loadReplay(document);
  if (!webglAvailable()) throw new Error('this browser has no WebGL 2');
  const ui = new Ui(document, replay);
  const viewer = new Viewer(ui.view, replay);
  await viewer.loadScene();
  const meta = replay.meta;

  let t = 0;
  let playing = false;
  let frames = 0;
  const setTime = (value) => {
    t = Math.min(replay.duration, Math.max(0, Number(value) || 0));
    const s = viewer.setTime(t);
    ui.update(s, replay.roundIndex(t));
  };
  const setPlaying = (on) => {
    playing = on && replay.duration > 0;
    if (playing && t >= replay.duration) setTime(0);
    ui.play.textContent = playing ? 'Pause' : 'Play';
  };
  const stepRound = (dir) => {
    setPlaying(false);
    const k = replay.roundIndex(t) + dir;
    if (k < 0) setTime(0);
    else if (k < replay.rounds) setTime(replay.round(k).t);
  };

  ui.play.addEventListener('click', () => setPlaying(!playing));
  ui.prev.addEventListener('click', () => stepRound(-1));
  ui.next.addEventListener('click', () => stepRound(+1));
  ui.slider.addEventListener('input', () => {
    setPlaying(false);
    setTime(ui.slider.value);
  });
  ui.strip.addEventListener('click', (e) => {
    const r = ui.strip.getBoundingClientRect();
    setPlaying(false);
    setTime(((e.clientX - r.left) / r.width) * replay.duration);
  });
  ui.follow.addEventListener('change', () => viewer.setFollow(ui.follow.value));
  ui.overview.addEventListener('click', () => {
    ui.follow.value = 'free';
    viewer.setFollow('free');
    viewer.overview();
  });
  document.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLSelectElement) return;
    if (e.key === ' ') {
      e.preventDefault();
      setPlaying(!playing);
    } else if (e.key === 'ArrowLeft') {
      e.preventDefault();
      stepRound(-1);
    } else if (e.key === 'ArrowRight') {
      e.preventDefault();
      stepRound(+1);
    } else if (e.key === 'Home') {
      setTime(0);
    } else if (e.key === 'End') {
      setTime(replay.duration);
    }
  });

  ui.addLayer('scene', 'scene', true, (on) => viewer.setVisible('scene', on));
  if (meta.cut_z_m !== null && meta.cut_z_m !== undefined) {
    const zmax = meta.region ? meta.region.max[2] : meta.cut_z_m + 5;
    ui.addCut(meta.cut_z_m, zmax, true, (on, z) => viewer.setCut(on, z));
  }
  ui.addLayer('flown', 'flown trajectory', true, (on) => viewer.setVisible('flown', on));
  ui.addLayer('reference', 'reference', true, (on) => viewer.setVisible('reference', on));
  ui.addLayer('candidates', 'round candidates', true, (on) => viewer.setVisible('candidates', on));
  ui.addLayer('frustum', 'camera frustum', true, (on) => viewer.setVisible('frustum', on));
  ui.addLayer('markers', 'markers', true, (on) => viewer.setVisible('markers', on));
  window.addEventListener('resize', () => ui.drawStrip());

  let last = null;
  const loop = (now) => {
    if (playing && last !== null) {
      const dt = Math.min(0.1, (now - last) / 1000) * Number(ui.rate.value);
      setTime(t + dt);
      if (t >= replay.duration) setPlaying(false);
    }
    last = now;
    if (viewer.renderIfNeeded()) ++frames;
    requestAnimationFrame(loop);
  };

  viewer.resize();
  ui.drawStrip();
  setTime(0);
  viewer.renderIfNeeded();
  ++frames;
  requestAnimationFrame(loop);

  Object.assign(api, {
    duration: replay.duration,
    rounds: replay.rounds,
    time: () => t,
    setTime,
    vehicle: () => viewer.vehicle.position.toArray(),
    round: () => replay.roundIndex(t),
    rendered: () => frames,
    ready: true,
  });
}

start().catch((e) => {
  api.error = String(e && e.message ? e.message : e);
  showError(document, api.error);
  console.error('arcnav replay:', e);
});
