// 3D replay of recorded episodes (three.js): the vertiport's components, UAV spheres coloured
// by mission with trails, NCE spheres, event markers, the safety layer's interventions as a halo
// on the UAV sphere at their step; one pane per controller, all driven by one
// timeline and seen through one shared orbit camera (world frame: z up, metres).
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

export const COLOURS = {
  landing: 0x2f6fdf, takeoff: 0xe8833a, nce: 0x8a8f98, collision: 0xd92d20, success: 0x12a150,
  boundary: 0xd4a000, timeout: 0x9e77ed, pad: 0x6c8a6e, structure: 0x9aa3ad,
  intervention: 0x06a3c4, fallback: 0xd6249f,  // the safety layer changed the command / by its fallback
};

/** The safety layer's interventions of an episode by record: t -> [[t, uav, fallback, path, |change|], ...]. */
export function interventionsByStep(ep) {
  const byStep = new Map();
  for (const it of ep.interventions ?? []) {
    if (!byStep.has(it[0])) byStep.set(it[0], []);
    byStep.get(it[0]).push(it);
  }
  return byStep;
}

/** Where an event's result is first seen: the record after the step that produced it. */
export const eventRecord = (ep, ev) => Math.min(ev[0] + 1, ep.records - 1);

/** Status of UAV i at record t, from the episode's status changes. */
export function statusAt(ep, i, t) {
  let s = 'active';
  for (const [tc, uav, status] of ep.status) {
    if (tc > t) break;
    if (uav === i) s = status;
  }
  return s;
}

const v3 = (a) => new THREE.Vector3(a[0], a[1], a[2]);

/** One episode: its scene and the overlay (title, status line) over its part of the canvas. */
export class ReplayPane {
  constructor(container, ep, title, index, count) {
    this.ep = ep;
    this.t = -1;
    this.index = index;
    this.count = count;
    this.root = document.createElement('div');
    this.root.className = 'pane';
    this.root.style.left = `${(100 * index) / count}%`;
    this.root.style.width = `${100 / count}%`;
    const label = document.createElement('div');
    label.className = 'title';
    label.textContent = title;
    this.statusLine = document.createElement('div');
    this.statusLine.className = 'status';
    this.root.append(label, this.statusLine);
    container.append(this.root);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xeef1f5);
    this.buildScene();
  }

  buildScene() {
    const { header } = this.ep, scene = this.scene;
    scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(4, -6, 10);
    scene.add(sun);

    // Ground grid (1 m) in the airspace floor and the airspace box, as plain line segments: one
    // shader program for every line of the scene keeps the first frame fast.
    const lo = v3(header.airspace.lo), hi = v3(header.airspace.hi);
    const grid = [];
    for (let x = Math.ceil(lo.x); x <= hi.x; ++x) grid.push(x, lo.y, lo.z, x, hi.y, lo.z);
    for (let y = Math.ceil(lo.y); y <= hi.y; ++y) grid.push(lo.x, y, lo.z, hi.x, y, lo.z);
    const gridGeom = new THREE.BufferGeometry();
    gridGeom.setAttribute('position', new THREE.Float32BufferAttribute(grid, 3));
    scene.add(new THREE.LineSegments(gridGeom, new THREE.LineBasicMaterial({ color: 0xcfd5dd })));
    const box = new THREE.EdgesGeometry(new THREE.BoxGeometry(hi.x - lo.x, hi.y - lo.y, hi.z - lo.z));
    const boxLines = new THREE.LineSegments(box, new THREE.LineBasicMaterial({ color: 0x98a2b3 }));
    boxLines.position.copy(lo.clone().add(hi).multiplyScalar(0.5));
    scene.add(boxLines);

    // The components: cylinders with flat caps (centre, unit axis, radius, full length).
    const up = new THREE.Vector3(0, 1, 0);
    for (const c of header.components) {
      const geom = new THREE.CylinderGeometry(c.radius, c.radius, c.length, 32);
      const mat = new THREE.MeshLambertMaterial({
        color: c.kind === 'pad' ? COLOURS.pad : COLOURS.structure });
      const mesh = new THREE.Mesh(geom, mat);
      mesh.quaternion.setFromUnitVectors(up, v3(c.axis).normalize());
      mesh.position.copy(v3(c.center));
      mesh.name = c.name;
      scene.add(mesh);
    }

    const ep = this.ep, n = ep.n_uav;
    this.uavs = [];
    this.trails = [];
    const sphere = new THREE.SphereGeometry(header.uav_radius, 24, 16);
    header.missions.forEach((m, i) => {
      const colour = COLOURS[m.type] ?? COLOURS.landing;
      const mesh = new THREE.Mesh(sphere, new THREE.MeshLambertMaterial({ color: colour, transparent: true }));
      mesh.userData.colour = colour;
      scene.add(mesh);
      this.uavs.push(mesh);
      // Destination: a small wire sphere in the mission colour.
      const dest = new THREE.Mesh(new THREE.SphereGeometry(header.uav_radius * 0.6, 10, 8),
        new THREE.MeshBasicMaterial({ color: colour, wireframe: true }));
      dest.position.copy(v3(m.destination));
      scene.add(dest);
      // Trail: every recorded position, drawn up to the current record.
      const pts = new Float32Array(ep.records * 3);
      for (let t = 0; t < ep.records; ++t) {
        for (let k = 0; k < 3; ++k) pts[3 * t + k] = ep.uav_p[(t * n + i) * 3 + k];
      }
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(pts, 3));
      const line = new THREE.Line(g, new THREE.LineBasicMaterial({ color: colour }));
      scene.add(line);
      this.trails.push(line);
    });

    this.nces = [];
    const nceGeom = new THREE.SphereGeometry(header.nce_radius, 24, 16);
    for (let k = 0; k < ep.n_nce; ++k) {
      const mesh = new THREE.Mesh(nceGeom, new THREE.MeshLambertMaterial({
        color: COLOURS.nce, transparent: true, opacity: 0.55 }));
      scene.add(mesh);
      this.nces.push(mesh);
    }

    // Safety-layer interventions: a translucent halo around the UAV at the records where the
    // layer changed its command (colour: by the projection or by the fallback).
    this.interventions = interventionsByStep(ep);
    const haloGeom = new THREE.SphereGeometry(header.uav_radius * 1.7, 20, 12);
    this.halos = header.missions.map(() => {
      const halo = new THREE.Mesh(haloGeom, new THREE.MeshBasicMaterial({
        color: COLOURS.intervention, transparent: true, opacity: 0.45, depthWrite: false }));
      halo.visible = false;
      halo.userData.kind = null;
      scene.add(halo);
      return halo;
    });

    // Events, marked where the UAV was when the result was first seen.
    this.markers = [];
    for (const ev of ep.events) {
      const [, type, uav] = ev;
      const t = eventRecord(ep, ev);
      const colour = COLOURS[type] ?? COLOURS.boundary;
      const geom = type === 'collision' ? new THREE.OctahedronGeometry(header.uav_radius * 2.2)
        : new THREE.TorusGeometry(header.uav_radius * 1.8, header.uav_radius * 0.35, 8, 24);
      const mesh = new THREE.Mesh(geom, new THREE.MeshBasicMaterial({
        color: colour, wireframe: type === 'collision', transparent: true, opacity: 0.9 }));
      mesh.position.set(...this.uavAt(uav, t));
      mesh.userData.t = t;
      scene.add(mesh);
      this.markers.push(mesh);
    }
  }

  /** [x, y, z] of UAV i at record t (metres, 0.1 mm as embedded). */
  uavAt(i, t) {
    const o = (t * this.ep.n_uav + i) * 3, p = this.ep.uav_p;
    return [p[o], p[o + 1], p[o + 2]];
  }

  setStep(tRequested) {
    const ep = this.ep, t = Math.max(0, Math.min(tRequested, ep.records - 1));
    this.t = t;
    const counts = {};
    this.uavs.forEach((mesh, i) => {
      mesh.position.set(...this.uavAt(i, t));
      const s = statusAt(ep, i, t);
      counts[s] = (counts[s] ?? 0) + 1;
      const m = mesh.material;
      m.color.setHex(s === 'active' ? mesh.userData.colour : COLOURS[s] ?? mesh.userData.colour);
      m.opacity = s === 'active' || s === 'collision' ? 1 : 0.35;
      this.trails[i].geometry.setDrawRange(0, t + 1);
    });
    for (const halo of this.halos) {
      halo.visible = false;
      halo.userData.kind = null;
    }
    const here = this.interventions.get(t) ?? [];
    for (const [, uav, fallback] of here) {
      const halo = this.halos[uav];
      halo.visible = true;
      halo.userData.kind = fallback ? 'fallback' : 'changed';
      halo.material.color.setHex(fallback ? COLOURS.fallback : COLOURS.intervention);
      halo.position.set(...this.uavAt(uav, t));
    }
    this.nces.forEach((mesh, k) => {
      const o = (t * ep.n_nce + k) * 3;
      mesh.position.set(ep.nce_p[o], ep.nce_p[o + 1], ep.nce_p[o + 2]);
    });
    for (const m of this.markers) {
      m.visible = t >= m.userData.t;
      m.scale.setScalar(t === m.userData.t ? 1.6 : 1);
    }
    const dt = ep.header.dt;
    const end = tRequested > ep.records - 1 ? ' (episode over)' : '';
    this.statusLine.textContent = `t = ${t} (${(t * dt).toFixed(1)} s) of ${ep.records - 1}${end} · `
      + Object.entries(counts).map(([k, v]) => `${v} ${k}`).join(', ')
      + (here.length ? ` · safety layer changed ${here.length} command${here.length > 1 ? 's' : ''}`
        + `${here.some((x) => x[2]) ? ` (${here.filter((x) => x[2]).length} by its fallback)` : ''}: `
        + here.map(([, uav, , path, change]) => `uav${uav} ${path} |Δa| ${change.toFixed(3)}`).join(', ') : '');
  }

  dispose() {
    this.scene.traverse((o) => {
      o.geometry?.dispose();
      o.material?.dispose();
    });
    this.root.remove();
  }
}

/** The timeline shared by one or two panes: play, pause, step, scrub, speed, follow. One WebGL
 *  canvas draws every pane (a viewport each), so shaders are compiled once per page. */
export class Replay {
  constructor(ui) {
    this.ui = ui;  // {panes, slider, label, play, speed, follow, marks, events}
    this.panes = [];
    this.t = 0;
    this.playing = false;
    this.speed = 1;
    this.follow = -1;
    this.camera = new THREE.PerspectiveCamera(45, 1.6, 0.05, 200);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(4.2, -5.2, 3.6);
    this.target = new THREE.Vector3(0, 0, 1);
    this.camera.lookAt(this.target);
    this.renderer = new THREE.WebGLRenderer({ antialias: false });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setScissorTest(true);
    ui.panes.append(this.renderer.domElement);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.copy(this.target);
    this.controls.addEventListener('change', () => { this.dirty = true; });
    this.dirty = true;
    this.last = performance.now();
    this.acc = 0;
    const loop = (now) => {
      this.tick(now);
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  get maxT() {
    return Math.max(0, ...this.panes.map((p) => p.ep.records - 1));
  }

  open(episodes, titles) {
    for (const p of this.panes) p.dispose();
    this.panes = episodes.map((ep, k) => new ReplayPane(this.ui.panes, ep, titles[k], k, episodes.length));
    this.ui.slider.max = String(this.maxT);
    this.ui.follow.replaceChildren(new Option('free camera', '-1'),
      ...(episodes[0]?.header.missions ?? []).map((m, i) => new Option(`follow uav${i} (${m.type})`, String(i))));
    this.follow = -1;
    this.setStep(0);
  }

  setStep(t) {
    this.t = Math.max(0, Math.min(Math.round(t), this.maxT));
    for (const p of this.panes) p.setStep(this.t);
    this.ui.slider.value = String(this.t);
    const dt = this.panes[0]?.ep.header.dt ?? 0.1;
    this.ui.label.textContent = `step ${this.t} / ${this.maxT}  (${(this.t * dt).toFixed(1)} s)`;
    this.applyFollow();
    this.dirty = true;
    this.onStep?.(this.t);
  }

  applyFollow() {
    if (this.follow < 0 || !this.panes.length) return;
    const pane = this.panes[0];
    const p = new THREE.Vector3(...pane.uavAt(this.follow, Math.min(this.t, pane.ep.records - 1)));
    this.camera.position.add(p.clone().sub(this.controls.target));
    this.controls.target.copy(p);
    this.controls.update();
  }

  setFollow(i) {
    this.follow = i;
    this.applyFollow();
    this.dirty = true;
  }

  play() {
    if (this.t >= this.maxT) this.setStep(0);
    this.playing = true;
    this.last = performance.now();
    this.acc = 0;
    this.ui.play.textContent = '⏸';
  }

  pause() {
    this.playing = false;
    this.ui.play.textContent = '▶';
  }

  tick(now) {
    if (this.playing && this.panes.length) {
      const dt = this.panes[0].ep.header.dt;
      this.acc += ((now - this.last) / 1000) * this.speed / dt;
      const steps = Math.floor(this.acc);
      if (steps > 0) {
        this.acc -= steps;
        this.setStep(this.t + steps);
        if (this.t >= this.maxT) this.pause();
      }
    }
    this.last = now;
    if (this.dirty) this.render();
  }

  render() {
    this.dirty = false;
    const canvas = this.renderer.domElement, w = canvas.clientWidth, h = canvas.clientHeight;
    if (!w || !h) return;
    if (canvas.width !== Math.round(w * this.renderer.getPixelRatio())
        || canvas.height !== Math.round(h * this.renderer.getPixelRatio())) {
      this.renderer.setSize(w, h, false);
    }
    const n = Math.max(1, this.panes.length), pw = w / n;
    this.camera.aspect = pw / h;
    this.camera.updateProjectionMatrix();
    if (!this.panes.length) {
      this.renderer.setViewport(0, 0, w, h);
      this.renderer.setScissor(0, 0, w, h);
      this.renderer.setClearColor(0xeef1f5);
      this.renderer.clear();
    }
    this.panes.forEach((p, k) => {
      // A 1 px gap between panes.
      this.renderer.setViewport(k * pw, 0, pw - (k < n - 1 ? 1 : 0), h);
      this.renderer.setScissor(k * pw, 0, pw - (k < n - 1 ? 1 : 0), h);
      this.renderer.render(p.scene, this.camera);
    });
  }
}
