// The 3-D view: the scene from the page's glTF, the flown and reference trajectories
// coloured by speed, the vehicle with its camera frustum, the current round's candidates,
// and markers (start, goal, collision, closest approach). Everything is placed in W (z up).

import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { Line2 } from 'three/addons/lines/Line2.js';
import { LineGeometry } from 'three/addons/lines/LineGeometry.js';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import { LineSegments2 } from 'three/addons/lines/LineSegments2.js';
import { LineSegmentsGeometry } from 'three/addons/lines/LineSegmentsGeometry.js';
import { CSS2DRenderer, CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';

import { KIND_COLORS, speedColor } from './colors.js';
import { Sample } from './data.js';

const PART_MATERIALS = {
  ground: { color: 0xa3a794, roughness: 1.0 },
  cylinders: { color: 0x7b5b3d, roughness: 0.9 },
  boxes: { color: 0xa4a8b0, roughness: 0.8 },
  mesh: { color: 0xb6a892, roughness: 0.95 },
};

function label(text, className) {
  const div = document.createElement('div');
  div.className = `arcnav-label ${className || ''}`;
  div.textContent = text;
  return new CSS2DObject(div);
}

/** A quadrotor about 0.5 m across, x forward (FLU), and its collision sphere. */
function makeVehicle(radius) {
  const g = new THREE.Group();
  const dark = new THREE.MeshStandardMaterial({ color: 0x2b2b2b, roughness: 0.6 });
  const body = new THREE.Mesh(new THREE.BoxGeometry(0.22, 0.14, 0.07), dark);
  g.add(body);
  const nose = new THREE.Mesh(
    new THREE.ConeGeometry(0.04, 0.12, 12).rotateZ(-Math.PI / 2),
    new THREE.MeshStandardMaterial({ color: 0xe03030 }),
  );
  nose.position.set(0.16, 0, 0);
  g.add(nose);
  const rotor = new THREE.MeshStandardMaterial({
    color: 0x4a90d9,
    transparent: true,
    opacity: 0.65,
  });
  for (const [sx, sy] of [
    [1, 1],
    [1, -1],
    [-1, 1],
    [-1, -1],
  ]) {
    const arm = new THREE.Mesh(new THREE.BoxGeometry(0.02, 0.02, 0.02), dark);
    const len = Math.hypot(0.17, 0.17);
    arm.scale.set(len / 0.02, 1, 1);
    arm.position.set((sx * 0.17) / 2, (sy * 0.17) / 2, 0);
    arm.rotation.z = Math.atan2(sy, sx);
    g.add(arm);
    const disc = new THREE.Mesh(new THREE.CylinderGeometry(0.1, 0.1, 0.01, 24), rotor);
    disc.rotation.x = Math.PI / 2;
    disc.position.set(sx * 0.17, sy * 0.17, 0.04);
    g.add(disc);
  }
  const sphere = new THREE.Mesh(
    new THREE.SphereGeometry(radius, 24, 16),
    new THREE.MeshBasicMaterial({
      color: 0xffffff,
      transparent: true,
      opacity: 0.18,
      depthWrite: false,
    }),
  );
  g.add(sphere);
  return g;
}

/** Lines from the camera's origin to its image corners at depth_m, in the camera frame C. */
function makeFrustum(camera, depth_m) {
  const { width_px: w, height_px: h, fx_px: fx, fy_px: fy, cx_px: cx, cy_px: cy } = camera;
  const corner = (u, v) =>
    new THREE.Vector3(((u - cx) * depth_m) / fx, ((v - cy) * depth_m) / fy, depth_m);
  const c = [
    corner(-0.5, -0.5),
    corner(w - 0.5, -0.5),
    corner(w - 0.5, h - 0.5),
    corner(-0.5, h - 0.5),
  ];
  const o = new THREE.Vector3();
  const pts = [];
  for (let i = 0; i < 4; ++i) pts.push(o, c[i], c[i], c[(i + 1) % 4]);
  const lines = new THREE.LineSegments(
    new THREE.BufferGeometry().setFromPoints(pts),
    new THREE.LineBasicMaterial({ color: 0x222222, transparent: true, opacity: 0.8 }),
  );
  const face = new THREE.Mesh(
    new THREE.BufferGeometry().setFromPoints([c[0], c[1], c[2], c[0], c[2], c[3]]),
    new THREE.MeshBasicMaterial({
      color: 0x88aaff,
      transparent: true,
      opacity: 0.12,
      side: THREE.DoubleSide,
      depthWrite: false,
    }),
  );
  const g = new THREE.Group();
  g.add(lines, face);
  return g;
}

export class Viewer {
  constructor(container, replay) {
    this.replay = replay;
    this.container = container;
    const meta = replay.meta;
    THREE.Object3D.DEFAULT_UP.set(0, 0, 1);

    this.renderer = new THREE.WebGLRenderer({ antialias: true });
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.renderer.localClippingEnabled = true;
    container.appendChild(this.renderer.domElement);
    this.labels = new CSS2DRenderer();
    this.labels.domElement.className = 'arcnav-labels';
    container.appendChild(this.labels.domElement);

    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xdfe5ec);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x59554c, 1.0));
    const sun = new THREE.DirectionalLight(0xffffff, 2.4);
    sun.position.set(-0.5, -0.8, 0.6);
    this.scene.add(sun);

    this.camera = new THREE.PerspectiveCamera(50, 1, 0.05, 2000);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, this.labels.domElement);
    this.controls.enableDamping = false;
    this.controls.addEventListener('change', () => this.requestRender());

    this.cutPlane = new THREE.Plane(new THREE.Vector3(0, 0, -1), meta.cut_z_m ?? 1e6);
    this.cutEnabled = meta.cut_z_m !== null && meta.cut_z_m !== undefined;
    this.sceneMaterials = [];
    this.world = new THREE.Group();
    this.scene.add(this.world);

    this.addTrajectories();
    this.addMarkers();
    this.vehicle = makeVehicle(meta.vehicle_radius_m);
    this.scene.add(this.vehicle);
    this.frustum = makeFrustum(meta.camera, Math.min(3.0, meta.camera.max_range_m));
    const X_BC = new THREE.Matrix4().fromArray(meta.camera.X_BC_row_major).transpose();
    this.frustum.applyMatrix4(X_BC);
    this.vehicle.add(this.frustum);

    // The committed primitive and its stop drawn thicker than the rest of the library.
    this.candidateMaterials = {
      thin: new LineMaterial({ linewidth: 2.0, vertexColors: true, worldUnits: false }),
      thick: new LineMaterial({ linewidth: 4.0, vertexColors: true, worldUnits: false }),
    };
    this.candidates = [];
    this.shownRound = -2;

    this.sample = new Sample();
    this.follow = 'free';
    this.lastFollowPos = null;
    this.dirty = true;
    this.resize();
    window.addEventListener('resize', () => this.resize());
    this.overview();
  }

  /** Loads the scene's glTF (from memory: no network, works from file://). */
  loadScene() {
    return new Promise((resolve, reject) => {
      new GLTFLoader().parse(
        this.replay.glb,
        '',
        (gltf) => {
          const root = gltf.scene;
          // The file is y up (glTF); its root node rotates W into it. Undo that rotation.
          root.rotation.x = Math.PI / 2;
          const meshes = [];
          root.traverse((o) => {
            if (o.isMesh) meshes.push(o);
          });
          for (const o of meshes) {
            const part = this.partOf(o);
            const look = PART_MATERIALS[part] || PART_MATERIALS.mesh;
            if (part === 'ground') {
              o.material = new THREE.MeshStandardMaterial({
                ...look,
                flatShading: true,
                metalness: 0,
              });
              continue;
            }
            // Front faces in the part's colour, back faces (a solid's inside where the cut
            // opens it, a mesh's other side) darker, like a section in a drawing.
            const front = new THREE.MeshStandardMaterial({
              ...look,
              flatShading: true,
              metalness: 0,
              side: THREE.FrontSide,
            });
            const back = new THREE.MeshStandardMaterial({
              color: new THREE.Color(look.color).multiplyScalar(0.45),
              roughness: 1,
              flatShading: true,
              metalness: 0,
              side: THREE.BackSide,
            });
            for (const m of [front, back]) {
              m.clippingPlanes = this.cutEnabled ? [this.cutPlane] : [];
              this.sceneMaterials.push(m);
            }
            o.material = front;
            const twin = new THREE.Mesh(o.geometry, back);
            twin.name = `${o.name}_back`;
            o.add(twin);
          }
          this.world.add(root);
          this.requestRender();
          resolve();
        },
        (e) => reject(new Error(`the scene's glTF does not load: ${e.message || e}`)),
      );
    });
  }

  partOf(o) {
    for (let n = o; n; n = n.parent) {
      for (const part of ['ground', 'cylinders', 'boxes']) if (n.name === part) return part;
      if (n.name && n.name.startsWith('mesh_')) return 'mesh';
    }
    return 'mesh';
  }

  addTrajectories() {
    const r = this.replay;
    const vmax = Math.max(0.1, r.meta.speed_max_mps);
    this.speedMax = vmax;
    const flown = [];
    const flownColors = [];
    const ref = [];
    const refColors = [];
    for (let i = 0; i < r.samples; ++i) {
      flown.push(r.value(i, 1), r.value(i, 2), r.value(i, 3));
      flownColors.push(
        ...speedColor(Math.hypot(r.value(i, 4), r.value(i, 5), r.value(i, 6)) / vmax),
      );
      ref.push(r.value(i, 10), r.value(i, 11), r.value(i, 12));
      refColors.push(
        ...speedColor(Math.hypot(r.value(i, 13), r.value(i, 14), r.value(i, 15)) / vmax),
      );
    }
    const line = (positions, colors, width, dashed) => {
      const g = new LineGeometry();
      g.setPositions(positions);
      g.setColors(colors);
      const m = new LineMaterial({
        linewidth: width,
        vertexColors: true,
        dashed,
        dashSize: 0.25,
        gapSize: 0.2,
        worldUnits: false,
      });
      // No depth writes: the round's candidates, drawn after, stay visible where the flight
      // followed them.
      m.depthWrite = false;
      const l = new Line2(g, m);
      l.renderOrder = 1;
      if (dashed) l.computeLineDistances();
      return l;
    };
    if (r.samples >= 2) {
      this.flown = line(flown, flownColors, 3.5, false);
      this.reference = line(ref, refColors, 1.5, true);
      this.scene.add(this.flown, this.reference);
    } else {
      this.flown = new THREE.Group();
      this.reference = new THREE.Group();
    }
  }

  addMarkers() {
    const meta = this.replay.meta;
    const v = (a) => new THREE.Vector3(a[0], a[1], a[2]);
    this.markers = new THREE.Group();
    const start = new THREE.Mesh(
      new THREE.SphereGeometry(0.25, 16, 12),
      new THREE.MeshStandardMaterial({ color: 0x2ca02c }),
    );
    start.position.copy(v(meta.start_W));
    start.add(label('start'));
    const goal = new THREE.Mesh(
      new THREE.SphereGeometry(meta.goal_tolerance_m, 24, 16),
      new THREE.MeshStandardMaterial({
        color: 0xffb000,
        transparent: true,
        opacity: 0.35,
        depthWrite: false,
      }),
    );
    goal.position.copy(v(meta.goal_W));
    goal.add(label('goal'));
    this.markers.add(start, goal);
    if (meta.collision) {
      const c = new THREE.Mesh(
        new THREE.SphereGeometry(meta.vehicle_radius_m * 1.15, 24, 16),
        new THREE.MeshBasicMaterial({ color: 0xff0000, wireframe: true }),
      );
      c.position.copy(v(meta.collision.p_W));
      c.add(label(`collision at ${meta.collision.t_s.toFixed(2)} s`, 'arcnav-label-bad'));
      this.markers.add(c);
    }
    if (meta.closest) {
      const p = v(meta.closest.p_W);
      const q = v(meta.closest.surface_W);
      const seg = new THREE.Line(
        new THREE.BufferGeometry().setFromPoints([p, q]),
        new THREE.LineBasicMaterial({ color: 0xff7f0e }),
      );
      const dot = new THREE.Mesh(
        new THREE.SphereGeometry(0.06, 12, 8),
        new THREE.MeshBasicMaterial({ color: 0xff7f0e }),
      );
      dot.position.copy(q);
      const mark = new THREE.Object3D();
      mark.position.copy(p);
      mark.add(
        label(
          `closest ${meta.closest.clearance_m.toFixed(2)} m at ${meta.closest.t_s.toFixed(1)} s`,
          'arcnav-label-warn',
        ),
      );
      this.markers.add(seg, dot, mark);
    }
    this.scene.add(this.markers);
  }

  /** The whole flight, seen across its start–goal line from above (steeper when cut). */
  overview() {
    const box = new THREE.Box3();
    const r = this.replay;
    const meta = r.meta;
    for (let i = 0; i < r.samples; ++i) {
      box.expandByPoint(new THREE.Vector3(r.value(i, 1), r.value(i, 2), r.value(i, 3)));
    }
    box.expandByPoint(new THREE.Vector3(...meta.start_W));
    box.expandByPoint(new THREE.Vector3(...meta.goal_W));
    const centre = box.getCenter(new THREE.Vector3());
    // The view direction: perpendicular to start→goal, from its right-hand side.
    const along = new THREE.Vector3(
      meta.goal_W[0] - meta.start_W[0],
      meta.goal_W[1] - meta.start_W[1],
      0,
    );
    if (along.lengthSq() < 1e-6) along.set(1, 0, 0);
    along.normalize();
    const side = new THREE.Vector3(along.y, -along.x, 0);
    // Extent of the box along and across the line of sight.
    const corners = [];
    for (let i = 0; i < 8; ++i) {
      corners.push(
        new THREE.Vector3(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, 0),
      );
    }
    const span = (axis) => {
      const d = corners.map((c) => c.clone().sub(centre).dot(axis));
      return Math.max(...d) - Math.min(...d);
    };
    const width = Math.max(6, span(along)) * 1.15;
    const depth = Math.max(6, span(side)) * 1.15;
    const vfov = THREE.MathUtils.degToRad(this.camera.fov);
    const hfov = 2 * Math.atan(Math.tan(vfov / 2) * this.camera.aspect);
    const elevation = THREE.MathUtils.degToRad(this.cutEnabled ? 62 : 48);
    const dist = Math.max(
      width / 2 / Math.tan(hfov / 2),
      depth / 2 / Math.tan(vfov / 2) / Math.sin(elevation),
    );
    this.camera.position
      .copy(centre)
      .addScaledVector(side, -dist * Math.cos(elevation))
      .add(new THREE.Vector3(0, 0, dist * Math.sin(elevation)));
    this.controls.target.copy(centre);
    this.controls.update();
    this.lastFollowPos = null;
    this.requestRender();
  }

  resize() {
    const w = this.container.clientWidth || 800;
    const h = this.container.clientHeight || 600;
    this.renderer.setSize(w, h, false);
    this.labels.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  setCut(enabled, z) {
    this.cutEnabled = enabled;
    this.cutPlane.constant = z;
    for (const m of this.sceneMaterials) {
      m.clippingPlanes = enabled ? [this.cutPlane] : [];
      m.needsUpdate = true;
    }
    this.requestRender();
  }

  setVisible(layer, visible) {
    const objects = {
      scene: [this.world],
      flown: [this.flown],
      reference: [this.reference],
      candidates: [this.candidatesGroup()],
      frustum: [this.frustum],
      markers: [this.markers],
    }[layer];
    for (const o of objects || []) o.visible = visible;
    if (layer === 'candidates') this.candidatesVisible = visible;
    if (layer === 'markers') {
      // CSS2D labels follow their objects' visibility only through the renderer's traversal.
      this.markers.traverse((o) => {
        if (o.isCSS2DObject) o.element.style.display = visible ? '' : 'none';
      });
    }
    this.requestRender();
  }

  candidatesGroup() {
    if (!this.candidatesRoot) {
      this.candidatesRoot = new THREE.Group();
      this.scene.add(this.candidatesRoot);
    }
    return this.candidatesRoot;
  }

  showRound(k) {
    if (k === this.shownRound) return;
    this.shownRound = k;
    const root = this.candidatesGroup();
    for (const c of this.candidates) {
      root.remove(c);
      c.geometry.dispose();
    }
    this.candidates = [];
    if (k < 0) return;
    // Draw order: infeasible under feasible under the stop and the chosen one.
    const order = { unchecked: 0, infeasible: 1, path: 2, feasible: 3, stop: 4, chosen: 5 };
    const list = this.replay.candidates(k).sort((a, b) => order[a.kind] - order[b.kind]);
    for (const weight of ['thin', 'thick']) {
      const pos = [];
      const col = [];
      for (const c of list) {
        const thick = c.kind === 'chosen' || c.kind === 'stop';
        if (thick !== (weight === 'thick')) continue;
        const rgb = new THREE.Color(KIND_COLORS[c.kind]);
        for (let i = 0; i + 1 < c.points.length / 3; ++i) {
          pos.push(...c.points.subarray(3 * i, 3 * i + 6));
          col.push(rgb.r, rgb.g, rgb.b, rgb.r, rgb.g, rgb.b);
        }
      }
      if (pos.length === 0) continue;
      const g = new LineSegmentsGeometry();
      g.setPositions(pos);
      g.setColors(col);
      const lines = new LineSegments2(g, this.candidateMaterials[weight]);
      // Over the trajectories (which write no depth), under nothing else.
      lines.renderOrder = weight === 'thick' ? 3 : 2;
      this.candidates.push(lines);
      root.add(lines);
    }
  }

  /** Places the vehicle at time t, shows the round in force then, moves a following camera. */
  setTime(t) {
    const s = this.replay.sampleAt(t, this.sample);
    this.vehicle.position.set(s.p[0], s.p[1], s.p[2]);
    this.vehicle.rotation.set(s.rpy[0], s.rpy[1], s.rpy[2], 'ZYX');
    this.showRound(this.replay.roundIndex(t));
    const p = this.vehicle.position;
    if (this.follow === 'chase') {
      const yaw = s.rpy[2];
      const back = new THREE.Vector3(-Math.cos(yaw), -Math.sin(yaw), 0);
      this.camera.position
        .copy(p)
        .addScaledVector(back, 4.5)
        .add(new THREE.Vector3(0, 0, 2.0));
      this.controls.target.copy(p).addScaledVector(back, -3.0);
      this.controls.update();
    } else if (this.follow === 'follow') {
      if (this.lastFollowPos) {
        const d = p.clone().sub(this.lastFollowPos);
        this.camera.position.add(d);
        this.controls.target.add(d);
        this.controls.update();
      }
      this.lastFollowPos = p.clone();
    }
    this.requestRender();
    return s;
  }

  setFollow(mode) {
    this.follow = mode;
    this.controls.enabled = mode !== 'chase';
    if (mode === 'follow') {
      // Start behind and above the vehicle, then keep that offset (orbit to change it).
      const yaw = this.sample.rpy[2];
      const p = this.vehicle.position;
      this.camera.position.set(p.x - 6 * Math.cos(yaw), p.y - 6 * Math.sin(yaw), p.z + 4);
      this.controls.target.copy(p);
      this.controls.update();
      this.lastFollowPos = p.clone();
    } else if (mode === 'free') {
      this.lastFollowPos = null;
    }
    this.setTime(this.sample.t);
  }

  requestRender() {
    this.dirty = true;
  }

  renderIfNeeded() {
    if (!this.dirty) return false;
    this.dirty = false;
    this.renderer.render(this.scene, this.camera);
    this.labels.render(this.scene, this.camera);
    return true;
  }
}
