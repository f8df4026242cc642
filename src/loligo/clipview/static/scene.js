// The 3D view: the raw and the compressed skeleton (capsules or lines, and the skin mesh when the clip has one)
// on a ground grid, an orbit camera that can follow the root.
import * as THREE from './vendor/three.module.js';
import { OrbitControls } from './vendor/OrbitControls.js';

export const COLORS = { reference: 0x4ea1ff, candidate: 0xffa043, worst: 0xff3030, hovered: 0xfff35c };
const CLEAR = 0x16181d;
const UP = new THREE.Vector3(0, 1, 0);

// Joint positions of a clip, (samples, bones, 3) float32, read at a fractional frame.
export class PoseTrack {
  constructor(values, bones) {
    this.values = values;
    this.bones = bones;
    this.samples = values.length / (3 * bones);
  }

  at(frame, out) {
    const last = this.samples - 1;
    const f = Math.min(Math.max(frame, 0), last);
    const i = Math.floor(f), j = Math.min(i + 1, last), u = f - i;
    const a = i * this.bones * 3, b = j * this.bones * 3;
    for (let k = 0; k < this.bones * 3; k++) out[k] = (1 - u) * this.values[a + k] + u * this.values[b + k];
    return out;
  }
}

// One skeleton: a capsule (or a line) from every bone's parent to the bone, a sphere at every joint.
class SkeletonView {
  constructor(scene, parents, color, radius, seeThrough) {
    this.parents = parents;
    this.color = new THREE.Color(color);
    this.pose = new Float32Array(parents.length * 3);
    this.offset = new THREE.Vector3();
    this.bones = parents.map((p, b) => b).filter(b => parents[b] >= 0);
    // The compressed skeleton is drawn wider and see-through over the raw one, so that both show where they meet.
    const material = new THREE.MeshLambertMaterial(
      seeThrough ? { color: 0xffffff, transparent: true, opacity: 0.5, depthWrite: false } : { color: 0xffffff });
    // A unit-height cylinder stretched to each bone's length, with a sphere at each joint: a capsule whose ends do
    // not stretch with the bone (CapsuleGeometry's caps would).
    this.capsules = new THREE.InstancedMesh(new THREE.CylinderGeometry(radius, radius, 1, 10), material, this.bones.length);
    this.joints = new THREE.InstancedMesh(new THREE.SphereGeometry(radius * 1.5, 10, 8), material, parents.length);
    const lineGeometry = new THREE.BufferGeometry();
    lineGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(this.bones.length * 6), 3));
    this.lines = new THREE.LineSegments(lineGeometry, new THREE.LineBasicMaterial({ color }));
    this.group = new THREE.Group();
    this.group.add(this.capsules, this.joints, this.lines);
    scene.add(this.group);
    this.setHighlight(-1, -1);
  }

  setHighlight(worst, hovered) {
    const colorOf = b => new THREE.Color(b === hovered ? COLORS.hovered : b === worst ? COLORS.worst : this.color);
    this.bones.forEach((b, k) => this.capsules.setColorAt(k, colorOf(b)));
    this.parents.forEach((p, b) => this.joints.setColorAt(b, colorOf(b)));
    this.capsules.instanceColor.needsUpdate = this.joints.instanceColor.needsUpdate = true;
  }

  setStyle(capsules) {
    this.capsules.visible = this.joints.visible = capsules;
    this.lines.visible = !capsules;
  }

  update(track, frame) {
    const pose = track.at(frame, this.pose);
    const m = new THREE.Matrix4(), q = new THREE.Quaternion(), s = new THREE.Vector3();
    const a = new THREE.Vector3(), b = new THREE.Vector3(), mid = new THREE.Vector3(), dir = new THREE.Vector3();
    const line = this.lines.geometry.attributes.position;
    this.bones.forEach((bone, k) => {
      a.fromArray(pose, this.parents[bone] * 3).add(this.offset);
      b.fromArray(pose, bone * 3).add(this.offset);
      dir.subVectors(b, a);
      const length = dir.length();
      q.setFromUnitVectors(UP, length > 1e-9 ? dir.divideScalar(length) : UP);
      s.set(1, length, 1);
      this.capsules.setMatrixAt(k, m.compose(mid.addVectors(a, b).multiplyScalar(0.5), q, s));
      line.setXYZ(2 * k, a.x, a.y, a.z);
      line.setXYZ(2 * k + 1, b.x, b.y, b.z);
    });
    q.identity();
    s.set(1, 1, 1);
    this.parents.forEach((p, bone) => this.joints.setMatrixAt(bone, m.compose(a.fromArray(pose, bone * 3).add(this.offset), q, s)));
    this.capsules.instanceMatrix.needsUpdate = this.joints.instanceMatrix.needsUpdate = line.needsUpdate = true;
    this.capsules.computeBoundingSphere();
    this.joints.computeBoundingSphere();
  }

  dispose(scene) {
    scene.remove(this.group);
    this.group.traverse(o => { o.geometry?.dispose(); o.material?.dispose(); });
  }
}

// A skinned mesh deformed on the CPU from per-sample skinning matrices (samples, joints, 12), row-major 3x4.
class SkinView {
  constructor(scene, skin, matrices, color) {
    this.skin = skin;
    this.matrices = matrices;
    this.joints = skin.joints;
    this.rest = skin.positions;
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(this.rest.length), 3));
    geometry.setIndex(new THREE.BufferAttribute(skin.indices, 1));
    const material = new THREE.MeshLambertMaterial({ color, transparent: true, opacity: 0.45, depthWrite: false, side: THREE.DoubleSide });
    this.mesh = new THREE.Mesh(geometry, material);
    this.offset = new THREE.Vector3();
    scene.add(this.mesh);
  }

  update(frame) {
    const samples = this.matrices.length / (12 * this.joints);
    const f = Math.min(Math.max(Math.round(frame), 0), samples - 1) * this.joints * 12;
    const out = this.mesh.geometry.attributes.position.array, rest = this.rest, m = this.matrices;
    const joint = this.skin.vertexJoints, weight = this.skin.vertexWeights;
    for (let v = 0; v < rest.length / 3; v++) {
      const x = rest[3 * v], y = rest[3 * v + 1], z = rest[3 * v + 2];
      let ox = 0, oy = 0, oz = 0;
      for (let k = 0; k < 4; k++) {
        const w = weight[4 * v + k];
        if (w === 0) continue;
        const o = f + joint[4 * v + k] * 12;
        ox += w * (m[o] * x + m[o + 1] * y + m[o + 2] * z + m[o + 3]);
        oy += w * (m[o + 4] * x + m[o + 5] * y + m[o + 6] * z + m[o + 7]);
        oz += w * (m[o + 8] * x + m[o + 9] * y + m[o + 10] * z + m[o + 11]);
      }
      out[3 * v] = ox + this.offset.x; out[3 * v + 1] = oy + this.offset.y; out[3 * v + 2] = oz + this.offset.z;
    }
    this.mesh.geometry.attributes.position.needsUpdate = true;
    this.mesh.geometry.computeVertexNormals();
    this.mesh.geometry.computeBoundingSphere();
  }

  dispose(scene) {
    scene.remove(this.mesh);
    this.mesh.geometry.dispose();
    this.mesh.material.dispose();
  }
}

export class SceneView {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    this.renderer.setClearColor(CLEAR);
    this.scene = new THREE.Scene();
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(3, 6, 4);
    this.scene.add(sun);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
    this.controls = new OrbitControls(this.camera, canvas);
    this.skeletons = {};
    this.skins = {};
    this.follow = true;
    this.sideBySide = false;
    this.root = new THREE.Vector3();
  }

  // A new clip: skeletons sized to it, the grid on its floor, the camera framing its first pose.
  setClip(meta, tracks, skin) {
    for (const view of [...Object.values(this.skeletons), ...Object.values(this.skins)]) view.dispose(this.scene);
    if (this.grid) this.scene.remove(this.grid);
    this.skeletons = {};
    this.skins = {};
    this.tracks = tracks;
    const first = tracks.reference.at(0, new Float32Array(meta.parents.length * 3));
    const box = new THREE.Box3().setFromArray(first);
    const height = Math.max(box.max.y - box.min.y, box.max.x - box.min.x, box.max.z - box.min.z, 1e-3);
    this.spacing = height * 0.8;
    for (const [name, track] of Object.entries(tracks)) {
      const candidate = name === 'candidate';
      this.skeletons[name] = new SkeletonView(this.scene, meta.parents, COLORS[name], height * (candidate ? 0.018 : 0.011), candidate);
      if (skin && skin[name]) this.skins[name] = new SkinView(this.scene, skin, skin[name], COLORS[name]);
    }
    const floor = meta.bounds.min[1];
    const span = Math.max(meta.bounds.max[0] - meta.bounds.min[0], meta.bounds.max[2] - meta.bounds.min[2], height) * 1.5;
    const step = 10 ** Math.floor(Math.log10(span / 4));
    const size = Math.ceil(span / step) * step;
    this.grid = new THREE.GridHelper(size, Math.round(size / step), 0x555c6a, 0x30343d);
    this.grid.position.set((meta.bounds.min[0] + meta.bounds.max[0]) / 2, floor, (meta.bounds.min[2] + meta.bounds.max[2]) / 2);
    this.scene.add(this.grid);
    const center = box.getCenter(new THREE.Vector3());
    this.controls.target.copy(center);
    this.camera.position.set(center.x + height * 0.6, center.y + height * 0.4, center.z + height * 2.0);
    this.camera.near = height / 100;
    this.camera.far = size * 20 + height * 100;
    this.camera.updateProjectionMatrix();
    this.root.fromArray(first, 0);
    this.controls.update();
  }

  setStyle(capsules, showMesh) {
    for (const view of Object.values(this.skeletons)) view.setStyle(capsules);
    for (const view of Object.values(this.skins)) view.mesh.visible = showMesh;
  }

  setHighlight(worst, hovered) {
    if (this.skeletons.candidate) this.skeletons.candidate.setHighlight(worst, hovered);
    if (this.skeletons.reference) this.skeletons.reference.setHighlight(-1, hovered);
  }

  // Where each skeleton stands: the compressed one beside the raw one when side by side.
  _offsets() {
    const dx = this.sideBySide && this.skeletons.candidate ? this.spacing : 0;
    return { reference: new THREE.Vector3(-dx / 2, 0, 0), candidate: new THREE.Vector3(dx / 2, 0, 0) };
  }

  draw(frame) {
    const offsets = this._offsets();
    for (const [name, view] of Object.entries(this.skeletons)) {
      view.offset.copy(offsets[name]);
      view.update(this.tracks[name], frame);
    }
    for (const [name, view] of Object.entries(this.skins)) {
      view.offset.copy(offsets[name]);
      if (view.mesh.visible) view.update(frame);
    }
    const root = new THREE.Vector3().fromArray(this.skeletons.reference.pose, 0);
    if (this.follow) {
      const delta = root.clone().sub(this.root);
      delta.y = 0;
      this.camera.position.add(delta);
      this.controls.target.add(delta);
    }
    this.root.copy(root);
    this._resize();
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }

  _resize() {
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    if (this.canvas.width !== Math.floor(w * window.devicePixelRatio) || this.canvas.height !== Math.floor(h * window.devicePixelRatio)) {
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / h;
      this.camera.updateProjectionMatrix();
    }
  }

  // Canvas pixel (CSS px from its top left) where joint `bone` of skeleton `name` is drawn.
  screenPoint(name, bone) {
    const view = this.skeletons[name];
    const p = new THREE.Vector3().fromArray(view.pose, bone * 3).add(view.offset).project(this.camera);
    return { x: (p.x + 1) / 2 * this.canvas.clientWidth, y: (1 - p.y) / 2 * this.canvas.clientHeight };
  }
}
