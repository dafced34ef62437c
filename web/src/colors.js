// Colours of the page: the candidates' kinds (the paper's library picture: infeasible red,
// feasible blue, chosen yellow, stop cyan) and a speed colour map.

export const KIND_COLORS = {
  infeasible: '#e0282e',
  feasible: '#2f6fdc',
  chosen: '#ffd21f',
  stop: '#19e3f0',
  unchecked: '#9a9a9a',
  path: '#1f9e48',
};

export const KIND_LABELS = {
  infeasible: 'infeasible',
  feasible: 'feasible',
  chosen: 'chosen',
  stop: 'its stop',
  unchecked: 'not checked',
  path: 'guidance path',
};

export const STATUS_COLORS = {
  committed: null,
  recovery_turn: '#ff8c1a',
  no_feasible_plan: '#e0282e',
  goal_reached: '#2ca02c',
  emergency_stop: '#c21fd1',
  waiting_for_data: '#b0b0b0',
};

// Speed: matplotlib's plasma from 0 to 0.85 (indigo, purple, pink, orange), so that no speed
// takes a candidate's yellow, cyan, red or blue.
const MAP = [
  [0.05, 0.03, 0.528],
  [0.254, 0.014, 0.615],
  [0.417, 0.001, 0.658],
  [0.562, 0.051, 0.642],
  [0.692, 0.165, 0.564],
  [0.798, 0.28, 0.47],
  [0.881, 0.393, 0.383],
  [0.949, 0.517, 0.295],
  [0.988, 0.652, 0.211],
];

/** RGB in [0, 1] for s in [0, 1] (clamped). */
export function speedColor(s) {
  const x = Math.min(1, Math.max(0, s)) * (MAP.length - 1);
  const i = Math.min(MAP.length - 2, Math.floor(x));
  const f = x - i;
  return MAP[i].map((c, k) => c + f * (MAP[i + 1][k] - c));
}

/** A CSS linear-gradient of the speed map, left to right. */
export function speedGradientCss() {
  const stops = MAP.map((c, i) => {
    const rgb = c.map((v) => Math.round(v * 255)).join(',');
    return `rgb(${rgb}) ${((100 * i) / (MAP.length - 1)).toFixed(0)}%`;
  });
  return `linear-gradient(to right, ${stops.join(', ')})`;
}
