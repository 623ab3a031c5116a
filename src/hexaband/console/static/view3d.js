// The 3D view: frame, drums, bands coloured by tension, the platform at the feedback pose and a ghost
// of it at the commanded pose, the pivot point (magenta), the work frame (axes) and the workspace's
// boundary at the present z and orientation (cyan line). Base frame in metres, z up; R = Rz(a)·Ry(b)·Rx(c).
import * as THREE from "./vendor/three.console.min.js";

const SLACK = new THREE.Color(0x3060ff), NOMINAL = new THREE.Color(0x30d050), HIGH = new THREE.Color(0xff3020);

const GREEN_AT = 0.35;   // fraction of the logarithmic tension range shown pure green

function tensionColour(force, limits) {
  // On a logarithmic scale of [f_min, f_max]: blue at f_min (slack), green at GREEN_AT, red at f_max.
  if (force === null) return new THREE.Color(0x888888);
  const [lo, hi] = limits;
  const u = force <= lo ? 0 : Math.min(Math.log(force / lo) / Math.log(hi / lo), 1);
  return u < GREEN_AT ? SLACK.clone().lerp(NOMINAL, u / GREEN_AT)
                      : NOMINAL.clone().lerp(HIGH, (u - GREEN_AT) / (1 - GREEN_AT));
}

function platformShape(joints, material) {
  const geometry = new THREE.BufferGeometry();
  const centre = joints.reduce((c, p) => [c[0] + p[0] / 6, c[1] + p[1] / 6, c[2] + p[2] / 6], [0, 0, 0]);
  const vertices = [];
  for (let k = 0; k < joints.length; k++) {
    vertices.push(...centre, ...joints[k], ...joints[(k + 1) % joints.length]);
  }
  geometry.setAttribute("position", new THREE.Float32BufferAttribute(vertices, 3));
  geometry.computeVertexNormals();
  return new THREE.Mesh(geometry, material);
}

export class View3D {
  constructor(container, note) {
    this.container = container;
    this.note = note;
    this.ok = false;
    try {
      this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    } catch (err) {
      note.textContent = `3D view unavailable (no WebGL in this browser): ${err.message}`;
      return;
    }
    this.ok = true;
    this.renderer.setPixelRatio(window.devicePixelRatio);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x10161d);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 20);
    this.camera.up.set(0, 0, 1);
    this.controls = new THREE.OrbitControls(this.camera, this.renderer.domElement);
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.2);
    sun.position.set(1, -1, 2);
    this.scene.add(sun);
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
    note.textContent = "drag to orbit, wheel to zoom · bands: blue slack → green → red at f_max · ghost: command";
  }

  resize() {
    if (!this.ok) return;
    const w = this.container.clientWidth, h = this.container.clientHeight;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / Math.max(h, 1);
    this.camera.updateProjectionMatrix();
    this.render();
  }

  build(model) {
    if (!this.ok) return;
    this.model = model;
    const drums = model.drum_points_m;
    // Frame: a ring through the drums and posts to a plate above them.
    const ring = [];
    const top = Math.max(...drums.map((p) => p[2])) + 0.08;
    for (let k = 0; k < drums.length; k++) {
      const a = drums[k], b = drums[(k + 1) % drums.length];
      ring.push(...a, ...b, ...a, a[0], a[1], top);
    }
    const frameGeometry = new THREE.BufferGeometry();
    frameGeometry.setAttribute("position", new THREE.Float32BufferAttribute(ring, 3));
    this.scene.add(new THREE.LineSegments(frameGeometry, new THREE.LineBasicMaterial({ color: 0x9aa4b0 })));
    // Drums: cylinders along their hinge axes.
    const drumMaterial = new THREE.MeshStandardMaterial({ color: 0xc0c4c8, metalness: 0.6, roughness: 0.4 });
    drums.forEach((p, k) => {
      const r = model.drum_radius_m[k], w = Math.max(model.drum_width_m[k] * 2, 0.02);
      const drum = new THREE.Mesh(new THREE.CylinderGeometry(r, r, w, 24), drumMaterial);
      drum.position.set(...p);
      drum.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), new THREE.Vector3(...model.hinge_axes[k]).normalize());
      this.scene.add(drum);
    });
    // Bands: six segments, coloured per band.
    this.bandGeometry = new THREE.BufferGeometry();
    this.bandGeometry.setAttribute("position", new THREE.Float32BufferAttribute(new Float32Array(36), 3));
    this.bandGeometry.setAttribute("color", new THREE.Float32BufferAttribute(new Float32Array(36), 3));
    this.scene.add(new THREE.LineSegments(this.bandGeometry, new THREE.LineBasicMaterial({ vertexColors: true })));
    // Platform (feedback) and its ghost (command).
    this.platform = platformShape(model.platform_joints_m, new THREE.MeshStandardMaterial(
      { color: 0x3d7bd9, side: THREE.DoubleSide, metalness: 0.2, roughness: 0.6 }));
    this.ghost = platformShape(model.platform_joints_m, new THREE.MeshBasicMaterial(
      { color: 0xffd400, wireframe: true, transparent: true, opacity: 0.6 }));
    this.scene.add(this.platform, this.ghost);
    this.scene.add(new THREE.AxesHelper(0.1));
    this.pivot = new THREE.Mesh(new THREE.SphereGeometry(0.008, 12, 8), new THREE.MeshBasicMaterial({ color: 0xff40ff }));
    this.workFrame = new THREE.AxesHelper(0.06);
    this.boundaryGeometry = new THREE.BufferGeometry();
    this.boundaryGeometry.setAttribute("position", new THREE.Float32BufferAttribute(new Float32Array(3 * 97), 3));
    this.boundary = new THREE.Line(this.boundaryGeometry, new THREE.LineBasicMaterial({ color: 0x30e0ff }));
    this.scene.add(this.pivot, this.workFrame, this.boundary);
    const home = model.home_mm_deg;
    const target = new THREE.Vector3(home[0] / 1e3, home[1] / 1e3, (home[2] / 1e3) / 2);
    this.camera.position.set(target.x + 0.8, target.y - 0.95, target.z + 0.25);
    this.controls.target.copy(target);
    this.controls.update();
    this.controls.addEventListener("change", () => this.render());
  }

  static place(object, pose) {
    object.position.set(pose[0], pose[1], pose[2]);
    object.rotation.set(pose[5], pose[4], pose[3], "ZYX");
    object.updateMatrixWorld(true);
  }

  update(frame, model) {
    if (!this.ok || !this.platform) return;
    View3D.place(this.platform, frame.pose_feedback_si);
    View3D.place(this.ghost, frame.pose_command_si);
    const pos = this.bandGeometry.attributes.position, col = this.bandGeometry.attributes.color;
    const joint = new THREE.Vector3();
    model.platform_joints_m.forEach((p, k) => {
      joint.set(...p).applyMatrix4(this.platform.matrixWorld);
      pos.setXYZ(2 * k, ...model.drum_points_m[k]);
      pos.setXYZ(2 * k + 1, joint.x, joint.y, joint.z);
      const c = tensionColour(frame.band_force_n[k], model.force_limits_n[k]);
      col.setXYZ(2 * k, c.r, c.g, c.b);
      col.setXYZ(2 * k + 1, c.r, c.g, c.b);
    });
    pos.needsUpdate = true;
    col.needsUpdate = true;
    if (frame.frames) {
      this.pivot.position.set(...frame.frames.pivot_base_m);
      View3D.place(this.workFrame, frame.frames.work_si);
    }
    const ring = (frame.workspace_xy_m || []).slice(0, 96);
    const b = this.boundaryGeometry.attributes.position;
    [...ring, ...ring.slice(0, 1)].forEach((p, k) => b.setXYZ(k, p[0], p[1], p[2]));   // closed: first point again
    this.boundaryGeometry.setDrawRange(0, ring.length ? ring.length + 1 : 0);
    b.needsUpdate = true;
    this.render();
  }

  render() {
    if (this.ok) this.renderer.render(this.scene, this.camera);
  }
}
