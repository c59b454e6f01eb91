// The 3D view: the pipe network of a `scene` message, the robot of each `frame` (modules,
// wheels with their wall contact and clamping, the camera head and its field of view), the
// end point, and three cameras (follow, orbit, the robot's nose camera).

import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

THREE.Object3D.DEFAULT_UP.set(0, 0, 1);

const COLORS = {
  background: 0x0a0d12,
  nose: 0xe8a33d,
  apex: 0x3aa0e8,
  middle: 0x9aa7b8,
  joint: 0x2b313c,
  wheelFree: 0x5b6473,
  wheelContact: 0x5ad67d,
  clamp: 0x36d6b4,
  camera: 0xff8a5b,
  goal: 0xff5da2,
  ring: 0x3b5b7a,
  glass: 0x8fb8de,
};

/** Renders per second at most (frames come at 30 Hz), and with software WebGL. */
const MAX_FPS = 30;
const MAX_FPS_SOFTWARE = 15;
/** Canvas pixels per CSS pixel with software WebGL: fewer pixels to fill and composite. */
const SOFTWARE_PIXEL_RATIO = 0.75;

/** The centerline as a curve parametrised by arclength. */
class Polyline extends THREE.Curve {
  constructor(points) {
    super();
    this.points = points.map((p) => new THREE.Vector3(p[0], p[1], p[2]));
    this.s = [0];
    for (let i = 1; i < this.points.length; i++) {
      this.s.push(this.s[i - 1] + this.points[i].distanceTo(this.points[i - 1]));
    }
    this.total = this.s[this.s.length - 1] || 1;
  }

  getPoint(t, target = new THREE.Vector3()) {
    const s = Math.min(Math.max(t, 0), 1) * this.total;
    let lo = 0;
    let hi = this.s.length - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (this.s[mid] <= s) lo = mid;
      else hi = mid;
    }
    const span = this.s[hi] - this.s[lo] || 1;
    return target.lerpVectors(this.points[lo], this.points[hi], (s - this.s[lo]) / span);
  }

  getUtoTmapping(u) {
    return u;
  }
}

function standard(color, extra = {}) {
  return new THREE.MeshStandardMaterial({ color, roughness: 0.55, metalness: 0.15, ...extra });
}

function disposeTree(obj) {
  obj.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    if (o.material) o.material.dispose();
  });
}

/** Whether WebGL runs in software (SwiftShader, llvmpipe): then it draws without antialiasing. */
function softwareWebGL() {
  const gl = document.createElement("canvas").getContext("webgl2");
  if (!gl) return false;
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
  const lose = gl.getExtension("WEBGL_lose_context");
  if (lose) lose.loseContext();
  return /swiftshader|llvmpipe|software/i.test(name);
}

export class View3D {
  constructor(container) {
    this.container = container;
    this.software = softwareWebGL();
    this.renderer = new THREE.WebGLRenderer({ antialias: !this.software });
    this.renderer.setPixelRatio(this.software ? SOFTWARE_PIXEL_RATIO : Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(COLORS.background);
    container.prepend(this.renderer.domElement);

    this.scene = new THREE.Scene();
    this.scene.add(new THREE.HemisphereLight(0xdfe8ff, 0x1a1f28, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(2, -3, 5);
    this.scene.add(sun);
    const fill = new THREE.DirectionalLight(0x9fc4ff, 0.6);
    fill.position.set(-3, 2, -1);
    this.scene.add(fill);

    this.camera = new THREE.PerspectiveCamera(50, 1, 0.005, 200);
    this.camera.position.set(-0.6, -0.9, 0.6);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    this.controls.addEventListener("change", () => (this.dirty = true));
    this.controls.enabled = false;

    this.world = null;
    this.robot = null;
    this.mode = "follow";
    this.look = "glass";
    this.center = new THREE.Vector3();
    this.heading = new THREE.Vector3(1, 0, 0);
    this.frame = null;
    this.dirty = true;

    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
    let last = 0;
    const period = 1000 / (this.software ? MAX_FPS_SOFTWARE : MAX_FPS) - 2;
    const loop = (now) => {
      if (now - last >= period) {
        last = now;
        this.tick();
      }
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  resize() {
    const w = Math.max(this.container.clientWidth, 1);
    const h = Math.max(this.container.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  /** Draws the network and builds the robot of a `scene` message. */
  setScene(msg) {
    if (this.world) {
      this.scene.remove(this.world);
      disposeTree(this.world);
    }
    if (this.robot) {
      this.scene.remove(this.robot.group);
      disposeTree(this.robot.group);
    }
    this.world = new THREE.Group();
    this.pipe = this.buildPipe(msg);
    this.world.add(this.pipe.group);
    this.world.add(this.buildEndPoint(msg));
    this.world.add(this.buildGrid(msg));
    this.scene.add(this.world);
    this.robot = this.buildRobot(msg);
    this.scene.add(this.robot.group);
    this.contactN = msg.contact_threshold_n;
    this.setLook(this.look);
    this.placed = false;
    this.dirty = true;
  }

  buildPipe(msg) {
    const group = new THREE.Group();
    const curve = new Polyline(msg.centerline);
    const segments = Math.max(msg.centerline.length - 1, 1);
    const tube = new THREE.TubeGeometry(curve, segments, msg.radius_m, 40, false);
    const wall = new THREE.Mesh(tube, standard(COLORS.glass));
    wall.renderOrder = 2;
    group.add(wall);

    const rings = [];
    const circle = new THREE.BufferGeometry().setFromPoints(
      Array.from({ length: 49 }, (_, i) => {
        const a = (i / 48) * Math.PI * 2;
        return new THREE.Vector3(0, Math.cos(a) * msg.radius_m, Math.sin(a) * msg.radius_m);
      }),
    );
    const ringAt = (s, color, opacity) => {
      const u = Math.min(Math.max(s / curve.total, 0), 1);
      const line = new THREE.Line(
        circle,
        new THREE.LineBasicMaterial({ color, transparent: true, opacity }),
      );
      line.position.copy(curve.getPointAt(u));
      const t = curve.getTangentAt(u);
      line.quaternion.setFromUnitVectors(new THREE.Vector3(1, 0, 0), t);
      rings.push(line);
      group.add(line);
    };
    for (let s = 0; s <= curve.total; s += 0.25) ringAt(s, COLORS.ring, 0.55);
    for (const seg of msg.segments) ringAt(seg.start_s, 0x6f93b8, 0.9);

    const centre = new THREE.Line(
      new THREE.BufferGeometry().setFromPoints(curve.points),
      new THREE.LineDashedMaterial({ color: 0x43536b, dashSize: 0.02, gapSize: 0.02 }),
    );
    centre.computeLineDistances();
    group.add(centre);
    return { group, wall, rings, curve };
  }

  buildEndPoint(msg) {
    const group = new THREE.Group();
    const n = msg.centerline.length;
    const end = new THREE.Vector3(...msg.end_point);
    const before = new THREE.Vector3(...msg.centerline[Math.max(n - 2, 0)]);
    const tangent = end.clone().sub(before).normalize();
    const r = msg.radius_m;
    const ring = new THREE.Mesh(
      new THREE.TorusGeometry(r * 1.05, r * 0.08, 12, 48),
      standard(COLORS.goal, { emissive: COLORS.goal, emissiveIntensity: 0.8 }),
    );
    ring.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), tangent);
    ring.position.copy(end);
    const disc = new THREE.Mesh(
      new THREE.CircleGeometry(r, 40),
      new THREE.MeshBasicMaterial({
        color: COLORS.goal,
        transparent: true,
        opacity: 0.22,
        side: THREE.DoubleSide,
        depthWrite: false,
      }),
    );
    disc.quaternion.copy(ring.quaternion);
    disc.position.copy(end);
    const beacon = new THREE.Mesh(
      new THREE.SphereGeometry(r * 0.18, 16, 12),
      new THREE.MeshBasicMaterial({ color: COLORS.goal }),
    );
    beacon.position.copy(end);
    group.add(ring, disc, beacon);
    return group;
  }

  buildGrid(msg) {
    const box = new THREE.Box3().setFromPoints(msg.centerline.map((p) => new THREE.Vector3(...p)));
    const size = box.getSize(new THREE.Vector3());
    const extent = Math.ceil(Math.max(size.x, size.y, 1) + 1);
    const grid = new THREE.GridHelper(extent, extent * 4, 0x243044, 0x171d28);
    grid.rotation.x = Math.PI / 2;
    const c = box.getCenter(new THREE.Vector3());
    grid.position.set(c.x, c.y, box.min.z - msg.radius_m - 0.08);
    return grid;
  }

  buildRobot(msg) {
    const g = msg.robot;
    const group = new THREE.Group();
    const kinds = ["nose", "apex", "middle", "middle", "apex", "nose"];
    const jointGeo = new THREE.SphereGeometry(g.body_radius_m * 1.08, 16, 12);
    const jointMat = standard(COLORS.joint);
    const links = g.module_lengths_m.map((len, i) => {
      const body = Math.max(len - 2 * g.body_radius_m, 0.004);
      const geo = new THREE.CapsuleGeometry(g.body_radius_m, body, 6, 20);
      geo.rotateZ(-Math.PI / 2);
      const mesh = new THREE.Mesh(geo, standard(COLORS[kinds[i]]));
      for (const end of [-1, 1]) {
        const j = new THREE.Mesh(jointGeo, jointMat);
        j.position.x = (end * len) / 2;
        mesh.add(j);
      }
      group.add(mesh);
      return mesh;
    });
    const R = g.wheel_radius_m;
    const width = Math.max(R * 0.75, 0.008);
    const tireGeo = new THREE.CylinderGeometry(R, R, width, 28);
    const spokeGeo = new THREE.BoxGeometry(R * 1.7, width * 1.08, R * 0.28);
    const haloGeo = new THREE.TorusGeometry(R * 1.12, R * 0.12, 8, 28);
    haloGeo.rotateX(Math.PI / 2);
    const wheels = Array.from({ length: 6 }, () => {
      const tire = new THREE.Mesh(tireGeo, standard(COLORS.wheelFree, { roughness: 0.9 }));
      const spoke = new THREE.Mesh(spokeGeo, standard(0xdfe6ef));
      const halo = new THREE.Mesh(
        haloGeo,
        standard(COLORS.clamp, { emissive: COLORS.clamp, emissiveIntensity: 1.2 }),
      );
      halo.visible = false;
      tire.add(spoke, halo);
      group.add(tire);
      return { tire, halo };
    });
    const head = new THREE.Group();
    const box = new THREE.Mesh(
      new THREE.BoxGeometry(0.014, 0.02, 0.02),
      standard(COLORS.camera),
    );
    const lens = new THREE.Mesh(
      new THREE.CylinderGeometry(0.006, 0.006, 0.006, 16),
      standard(0x111111, { metalness: 0.6, roughness: 0.2 }),
    );
    lens.rotation.z = Math.PI / 2;
    lens.position.x = 0.009;
    head.add(box, lens, this.buildFrustum(msg));
    group.add(head);
    return { group, links, wheels, head };
  }

  buildFrustum(msg) {
    const fov = ((msg.depth ? msg.depth.fov_deg : 90) * Math.PI) / 180;
    const aspect = msg.depth ? msg.depth.height / msg.depth.width : 1;
    const d = 0.09;
    const y = Math.tan(fov / 2) * d;
    const z = y * aspect;
    const corners = [
      [d, y, z],
      [d, -y, z],
      [d, -y, -z],
      [d, y, -z],
    ].map((c) => new THREE.Vector3(...c));
    const pts = [];
    for (let i = 0; i < 4; i++) {
      pts.push(new THREE.Vector3(), corners[i], corners[i], corners[(i + 1) % 4]);
    }
    return new THREE.LineSegments(
      new THREE.BufferGeometry().setFromPoints(pts),
      new THREE.LineBasicMaterial({ color: COLORS.camera, transparent: true, opacity: 0.6 }),
    );
  }

  /** Moves the robot to a `frame`'s poses and colours the wheels by contact and clamping. */
  setFrame(f) {
    if (!this.robot) return;
    this.frame = f;
    const place = (obj, pose) => {
      obj.position.set(pose.p[0], pose.p[1], pose.p[2]);
      obj.quaternion.set(pose.q[0], pose.q[1], pose.q[2], pose.q[3]);
    };
    f.links.forEach((pose, i) => place(this.robot.links[i], pose));
    f.wheels.forEach((pose, i) => {
      const w = this.robot.wheels[i];
      place(w.tire, pose);
      const contact = f.wheel_forces_n[i] > this.contactN;
      w.tire.material.color.setHex(contact ? COLORS.wheelContact : COLORS.wheelFree);
      w.halo.visible = f.clamped[i < 3 ? 0 : 1];
    });
    place(this.robot.head, f.camera);
    // Where the drawn front module is and which frame it shows, for the browser test.
    const front = this.robot.links[0].position;
    this.container.dataset.seq = String(f.seq);
    this.container.dataset.front = [front.x, front.y, front.z].map((v) => v.toFixed(4)).join(",");
    const first = f.links[0].p;
    const last = f.links[f.links.length - 1].p;
    this.center.set(0, 0, 0);
    for (const l of f.links) this.center.add(new THREE.Vector3(...l.p));
    this.center.divideScalar(f.links.length);
    const heading = new THREE.Vector3(first[0] - last[0], first[1] - last[1], first[2] - last[2]);
    if (heading.lengthSq() > 1e-8) this.heading.copy(heading.normalize());
    if (!this.placed) {
      this.placed = true;
      this.snapCamera();
    }
    this.dirty = true;
  }

  /** `glass` (semi-transparent), `cutaway` (the near wall removed) or `opaque`. */
  setLook(look) {
    this.look = look;
    if (!this.pipe) return;
    const m = this.pipe.wall.material;
    m.transparent = look === "glass";
    m.opacity = look === "glass" ? 0.16 : 1;
    m.depthWrite = look !== "glass";
    m.side = look === "cutaway" ? THREE.BackSide : THREE.DoubleSide;
    m.color.setHex(look === "glass" ? COLORS.glass : look === "cutaway" ? 0x6b7a8f : 0x7d8794);
    m.metalness = look === "opaque" ? 0.45 : 0.15;
    m.needsUpdate = true;
    this.dirty = true;
  }

  /** `follow` (behind the robot), `orbit` (drag to turn around the robot) or `nose`. */
  setCamera(mode) {
    this.mode = mode;
    this.controls.enabled = mode === "orbit";
    this.camera.fov = mode === "nose" ? 90 : 50;
    this.camera.updateProjectionMatrix();
    if (mode === "orbit") {
      this.controls.target.copy(this.center);
      this.controls.update();
    }
    this.snapCamera();
  }

  /** Where the follow camera wants to be: behind and above the robot. */
  followPose() {
    const up = new THREE.Vector3(0, 0, 1);
    if (Math.abs(this.heading.dot(up)) > 0.85) up.set(0, -1, 0);
    const side = new THREE.Vector3().crossVectors(this.heading, up).normalize();
    const lift = new THREE.Vector3().crossVectors(side, this.heading).normalize();
    return this.center
      .clone()
      .addScaledVector(this.heading, -0.55)
      .addScaledVector(lift, 0.3)
      .addScaledVector(side, -0.25);
  }

  snapCamera() {
    if (this.mode === "follow") {
      this.camera.position.copy(this.followPose());
      this.camera.lookAt(this.center);
    } else if (this.mode === "orbit" && !this.orbitStarted) {
      this.orbitStarted = true;
      const back = this.followPose().sub(this.center).multiplyScalar(2.2);
      this.camera.position.copy(this.center).add(back);
      this.controls.target.copy(this.center);
      this.controls.update();
    }
    this.lastCenter = this.center.clone();
    this.dirty = true;
  }

  tick() {
    if (this.mode === "follow") {
      const want = this.followPose();
      const gap = want.distanceTo(this.camera.position);
      if (gap > 1e-4) {
        this.camera.position.lerp(want, 0.12);
        this.camera.up.set(0, 0, 1);
        this.camera.lookAt(this.center);
        this.dirty = true;
      }
    } else if (this.mode === "orbit" && this.lastCenter) {
      const delta = this.center.clone().sub(this.lastCenter);
      if (delta.lengthSq() > 0) {
        this.camera.position.add(delta);
        this.controls.target.add(delta);
        this.controls.update();
        this.dirty = true;
      }
    } else if (this.mode === "nose" && this.frame) {
      const c = this.frame.camera;
      const q = new THREE.Quaternion(c.q[0], c.q[1], c.q[2], c.q[3]);
      this.camera.position.set(c.p[0], c.p[1], c.p[2]);
      this.camera.up.copy(new THREE.Vector3(0, 0, 1).applyQuaternion(q));
      this.camera.lookAt(
        this.camera.position.clone().add(new THREE.Vector3(1, 0, 0).applyQuaternion(q)),
      );
    }
    this.lastCenter = this.center.clone();
    if (this.robot) this.robot.head.visible = this.mode !== "nose";
    if (!this.dirty) return;
    this.dirty = false;
    this.renderer.render(this.scene, this.camera);
  }
}
