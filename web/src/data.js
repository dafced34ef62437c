// The replay's data, as src/arcnav/cli/replay.cc writes it into the page (format 1):
//
//   <script id="arcnav-replay-meta" type="application/json">  the header (JSON)
//   <script id="arcnav-replay-data" type="application/octet-stream"
//           data-encoding="gzip+base64">                       the payload
//
// The payload is one little-endian buffer, gzip'ed then base64'ed; header.sections[name] =
// {offset, bytes, type, columns} locates each part (offsets are 4-byte aligned):
//   glb                uint8    the scene as binary glTF (y up; its root node rotates W into it)
//   trajectory         float32  rows of header.trajectory_columns (t_s, x, y, z, vx, vy, vz,
//                               roll, pitch, yaw, x_ref, ..., vz_ref, clearance_m), ~20 Hz
//   round_time         float32  t_k of each planning round [s]
//   round_anchor       float32  3 per round: the point its candidates are relative to (W, m)
//   round_info         int32    6 per round: status (index into header.statuses), feasible,
//                               evaluated, depth image (-1 none), note (index into
//                               header.notes, -1 none), has a takeover point (0/1)
//   round_candidates   uint32   rounds + 1 prefix offsets into the candidates
//   candidate_kind     uint8    per candidate: index into header.kinds
//   candidate_points   uint32   candidates + 1 prefix offsets into the points
//   points             int16    3 per point: centimetres from the round's anchor
//   depth_time         float32  per depth image: its frame's time [s]
//   depth_X_WC         float32  12 per image: R_WC row-major, then p_WC [m]
//   depth_png_offsets  uint32   images + 1 prefix offsets into depth_png
//   depth_png          uint8    the images: palette PNGs (black = no return, dark red near
//                               to dark blue at max range)
// Everything is in the world frame W (ENU, z up), metres, seconds.

export const FORMAT = 1;

function base64ToBytes(text) {
  const binary = atob(text.replace(/\s+/g, ''));
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes;
}

async function gunzip(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'));
  return new Response(stream).arrayBuffer();
}

const TYPES = {
  uint8: Uint8Array,
  int16: Int16Array,
  int32: Int32Array,
  uint32: Uint32Array,
  float32: Float32Array,
};

/** Reads the page's header and payload. Throws with a message naming what is wrong. */
export async function loadReplay(doc) {
  const metaNode = doc.getElementById('arcnav-replay-meta');
  const dataNode = doc.getElementById('arcnav-replay-data');
  if (!metaNode || !dataNode) throw new Error('this page holds no arcnav replay data');
  const meta = JSON.parse(metaNode.textContent);
  if (meta.format !== FORMAT) {
    throw new Error(`replay data format ${meta.format}, this page script reads format ${FORMAT}`);
  }
  const buffer = await gunzip(base64ToBytes(dataNode.textContent));
  if (buffer.byteLength !== meta.payload_bytes) {
    throw new Error(`payload is ${buffer.byteLength} bytes, the header says ${meta.payload_bytes}`);
  }
  const section = (name) => {
    const s = meta.sections[name];
    if (!s) throw new Error(`payload has no section "${name}"`);
    const Type = TYPES[s.type];
    return new Type(buffer, s.offset, s.bytes / Type.BYTES_PER_ELEMENT);
  };
  const s = Object.fromEntries(Object.keys(meta.sections).map((k) => [k, section(k)]));
  const glbSection = meta.sections.glb;
  return new Replay(meta, s, buffer.slice(glbSection.offset, glbSection.offset + glbSection.bytes));
}

/** A sample of the flight at time t, interpolated. */
export class Sample {
  constructor() {
    this.t = 0;
    this.p = [0, 0, 0];
    this.v = [0, 0, 0];
    this.rpy = [0, 0, 0];
    this.pRef = [0, 0, 0];
    this.vRef = [0, 0, 0];
    this.clearance = 0;
  }
  get speed() {
    return Math.hypot(...this.v);
  }
}

function lerpAngle(a, b, s) {
  let d = b - a;
  while (d > Math.PI) d -= 2 * Math.PI;
  while (d < -Math.PI) d += 2 * Math.PI;
  return a + s * d;
}

export class Replay {
  constructor(meta, sections, glb) {
    this.meta = meta;
    this.s = sections;
    this.glb = glb;
    this.columns = meta.sections.trajectory.columns;
    this.samples = sections.trajectory.length / this.columns;
    this.rounds = sections.round_time.length;
    this.duration = this.samples > 0 ? this.value(this.samples - 1, 0) : 0;
    this.depthImages = sections.depth_time.length;
  }

  value(row, column) {
    return this.s.trajectory[row * this.columns + column];
  }

  /** Index of the last sample at or before t (binary search). */
  sampleIndex(t) {
    let lo = 0;
    let hi = this.samples - 1;
    if (t <= this.value(0, 0)) return 0;
    if (t >= this.value(hi, 0)) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (this.value(mid, 0) <= t) lo = mid;
      else hi = mid;
    }
    return lo;
  }

  /** The flight at time t, interpolated between the recorded samples. */
  sampleAt(t, out = new Sample()) {
    const i = this.sampleIndex(t);
    const j = Math.min(i + 1, this.samples - 1);
    const t0 = this.value(i, 0);
    const t1 = this.value(j, 0);
    const s = j > i && t1 > t0 ? Math.min(1, Math.max(0, (t - t0) / (t1 - t0))) : 0;
    const at = (c) => this.value(i, c) + s * (this.value(j, c) - this.value(i, c));
    out.t = t;
    for (let k = 0; k < 3; ++k) {
      out.p[k] = at(1 + k);
      out.v[k] = at(4 + k);
      out.rpy[k] = lerpAngle(this.value(i, 7 + k), this.value(j, 7 + k), s);
      out.pRef[k] = at(10 + k);
      out.vRef[k] = at(13 + k);
    }
    out.clearance = at(16);
    return out;
  }

  /** Index of the last round at or before t, -1 before the first. */
  roundIndex(t) {
    const times = this.s.round_time;
    let lo = -1;
    let hi = times.length;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (times[mid] <= t + 1e-6) lo = mid;
      else hi = mid;
    }
    return lo;
  }

  round(k) {
    const info = this.s.round_info.subarray(6 * k, 6 * k + 6);
    return {
      index: k,
      t: this.s.round_time[k],
      status: this.meta.statuses[info[0]],
      feasible: info[1],
      evaluated: info[2],
      depth: info[3],
      note: info[4] >= 0 ? this.meta.notes[info[4]] : '',
      hasTakeover: info[5] === 1,
      anchor: Array.from(this.s.round_anchor.subarray(3 * k, 3 * k + 3)),
    };
  }

  /** The candidates of round k: [{kind, points: Float32Array of xyz in W}]. */
  candidates(k) {
    const { round_candidates: rc, candidate_kind: kind, candidate_points: cp, points } = this.s;
    const a = this.s.round_anchor.subarray(3 * k, 3 * k + 3);
    const out = [];
    for (let c = rc[k]; c < rc[k + 1]; ++c) {
      const n = cp[c + 1] - cp[c];
      const p = new Float32Array(3 * n);
      for (let i = 0; i < n; ++i) {
        for (let d = 0; d < 3; ++d) p[3 * i + d] = a[d] + points[3 * (cp[c] + i) + d] / 100;
      }
      out.push({ kind: this.meta.kinds[kind[c]], points: p });
    }
    return out;
  }

  /** Depth image d: {t, R_WC (row-major 9), p_WC, png: Uint8Array}. */
  depth(d) {
    const X = this.s.depth_X_WC.subarray(12 * d, 12 * d + 12);
    const o = this.s.depth_png_offsets;
    return {
      t: this.s.depth_time[d],
      R_WC: Array.from(X.subarray(0, 9)),
      p_WC: Array.from(X.subarray(9, 12)),
      png: this.s.depth_png.subarray(o[d], o[d + 1]),
    };
  }
}
