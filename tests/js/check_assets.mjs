// Checks baked fas assets with the tools engines and pipelines use:
//   1. the Khronos glTF-Validator: zero errors (warnings and infos are printed);
//   2. glTF-Transform (NodeIO with EXT_meshopt_compression + KHR_mesh_quantization and the
//      meshoptimizer package's decoder): every LOD mesh has the point count its extras and the
//      FAS_surfel_hierarchy level record announce, with unit normals and positive radii;
//   3. three.js GLTFLoader.parse (no DOM needed for an asset without textures): every mesh
//      loads as THREE.Points with the same count.
// With --reference REF, each file's level positions (world space, i.e. after the LOD node's
// dequantizing transform) must match REF's within half a quantization step (plus float slack).
//
// usage: node check_assets.mjs [--reference REF.glb] FILE.gltf|FILE.glb ...
// Prints "N passed, N failed" and exits non-zero on any failure.
import fs from 'node:fs';
import path from 'node:path';
import { validateBytes } from 'gltf-validator';
import { Logger, NodeIO } from '@gltf-transform/core';
import { EXTMeshoptCompression, KHRMeshQuantization } from '@gltf-transform/extensions';
import { MeshoptDecoder } from 'meshoptimizer';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

// three's FileLoader reports progress with the DOM's ProgressEvent, which Node lacks.
if (typeof globalThis.ProgressEvent === 'undefined') {
  globalThis.ProgressEvent = class ProgressEvent {
    constructor(type, init = {}) {
      this.type = type;
      Object.assign(this, init);
    }
  };
}

let passed = 0;
let failed = 0;
function check(ok, what) {
  if (ok) {
    passed++;
  } else {
    failed++;
    console.error(`FAIL: ${what}`);
  }
}

async function validate(file) {
  const dir = path.dirname(file);
  const report = await validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      Promise.resolve(new Uint8Array(fs.readFileSync(path.join(dir, decodeURIComponent(uri))))),
  });
  const i = report.issues;
  for (const m of i.messages) {
    if (m.severity <= 1) console.log(`  validator ${m.severity === 0 ? 'ERROR' : 'warning'} ${m.code}: ${m.message} (${m.pointer})`);
  }
  console.log(`  validator ${report.validatorVersion}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints`);
  check(i.numErrors === 0, `${file}: glTF-Validator reports ${i.numErrors} errors`);
}

// World-space positions of every level, per glTF-Transform.
async function readWithGltfTransform(file) {
  await MeshoptDecoder.ready;
  const io = new NodeIO()
    .setLogger(new Logger(Logger.Verbosity.ERROR))
    .registerExtensions([EXTMeshoptCompression, KHRMeshQuantization])
    .registerDependencies({ 'meshopt.decoder': MeshoptDecoder });
  const doc = await io.read(file);
  const root = doc.getRoot();
  const levels = [];
  for (const node of root.listNodes()) {
    const mesh = node.getMesh();
    if (!mesh) continue;
    const prim = mesh.listPrimitives()[0];
    const m = node.getWorldMatrix();
    const pos = prim.getAttribute('POSITION');
    const nrm = prim.getAttribute('NORMAL');
    const rad = prim.getAttribute('_RADIUS');
    const count = pos.getCount();
    const world = new Float32Array(3 * count);
    const el = [0, 0, 0];
    let unit = true;
    let positive = true;
    for (let i = 0; i < count; i++) {
      pos.getElement(i, el);
      world[3 * i] = m[0] * el[0] + m[4] * el[1] + m[8] * el[2] + m[12];
      world[3 * i + 1] = m[1] * el[0] + m[5] * el[1] + m[9] * el[2] + m[13];
      world[3 * i + 2] = m[2] * el[0] + m[6] * el[1] + m[10] * el[2] + m[14];
      nrm.getElement(i, el);
      const len = Math.hypot(el[0], el[1], el[2]);
      if (Math.abs(len - 1) > 2e-3) unit = false;
      if (!(rad.getScalar(i) > 0)) positive = false;
    }
    levels.push({
      name: node.getName(),
      mode: prim.getMode(),
      count,
      extras: node.getExtras(),
      world,
      step: Math.max(Math.abs(m[0]), Math.abs(m[5]), Math.abs(m[10])),
      unit,
      positive,
    });
  }
  return levels;
}

function rawJson(file) {
  const bytes = fs.readFileSync(file);
  if (bytes.readUInt32LE(0) === 0x46546c67) {
    const len = bytes.readUInt32LE(12);
    return JSON.parse(bytes.subarray(20, 20 + len).toString('utf8'));
  }
  return JSON.parse(bytes.toString('utf8'));
}

async function readWithThree(file) {
  const bytes = fs.readFileSync(file);
  const loader = new GLTFLoader();
  loader.setMeshoptDecoder(MeshoptDecoder);
  const dir = path.dirname(path.resolve(file));
  // For a .gltf the loader fetches the .bin through FileLoader (fetch): give it a data URI instead.
  let data = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  if (bytes.readUInt32LE(0) !== 0x46546c67) {
    const json = JSON.parse(bytes.toString('utf8'));
    for (const b of json.buffers) {
      if (b.uri) b.uri = 'data:application/octet-stream;base64,' + fs.readFileSync(path.join(dir, decodeURIComponent(b.uri))).toString('base64');
    }
    data = JSON.stringify(json);
  }
  const gltf = await new Promise((resolve, reject) => loader.parse(data, '', resolve, reject));
  const counts = [];
  for (let m = 0; m < gltf.parser.json.meshes.length; m++) {
    const obj = await gltf.parser.getDependency('mesh', m);
    counts.push({ isPoints: obj instanceof THREE.Points, count: obj.geometry.attributes.position.count });
  }
  let sceneChildren = 0;
  gltf.scene.traverse((o) => { if (o.isPoints) sceneChildren++; });
  return { counts, sceneChildren };
}

async function main() {
  const args = process.argv.slice(2);
  let reference = null;
  const files = [];
  for (let i = 0; i < args.length; i++) {
    if (args[i] === '--reference') reference = args[++i];
    else files.push(args[i]);
  }
  if (files.length === 0) {
    console.error('usage: node check_assets.mjs [--reference REF.glb] FILE...');
    process.exit(2);
  }
  const ref = reference ? await readWithGltfTransform(reference) : null;
  for (const file of files) {
    console.log(file);
    await validate(file);
    const json = rawJson(file);
    const h = json.extensions && json.extensions.FAS_surfel_hierarchy;
    check(h && h.version === 1, `${file}: FAS_surfel_hierarchy version 1`);
    const levels = await readWithGltfTransform(file);
    check(levels.length === h.levels.length, `${file}: one mesh node per level`);
    const lod0 = json.nodes[0];
    const coverage = lod0.extras && lod0.extras.MSFT_screencoverage;
    if (levels.length > 1) {
      check(lod0.extensions.MSFT_lod.ids.length === levels.length - 1, `${file}: MSFT_lod lists the coarser levels`);
      check(Array.isArray(coverage) && coverage.length === levels.length, `${file}: MSFT_screencoverage has one value per level`);
      for (let l = 1; l < coverage.length; l++) check(coverage[l] <= coverage[l - 1], `${file}: screen coverage never increases`);
    }
    for (let l = 0; l < levels.length; l++) {
      const lv = levels[l];
      check(lv.name === `LOD${l}`, `${file}: node ${l} is named LOD${l}`);
      check(lv.mode === 0, `${file}: LOD${l} is POINTS`);
      check(lv.count === lv.extras.fas_count && lv.count === h.levels[l].count, `${file}: LOD${l} has ${lv.count} points, announced ${lv.extras.fas_count}`);
      check(lv.unit, `${file}: LOD${l} normals are unit length`);
      check(lv.positive, `${file}: LOD${l} radii are positive`);
      if (ref) {
        const r = ref[l];
        let worst = 0;
        for (let i = 0; i < lv.world.length; i++) worst = Math.max(worst, Math.abs(lv.world[i] - r.world[i]));
        const step = Math.max(lv.step === 1 ? 0 : lv.step, r.step === 1 ? 0 : r.step);
        check(r.count === lv.count && worst <= 0.5 * step * 1.01 + 1e-6, `${file}: LOD${l} positions within half a step of the reference (worst ${worst}, step ${step})`);
      }
    }
    const three = await readWithThree(file);
    check(three.counts.length === levels.length, `${file}: three.js loads every mesh`);
    for (let l = 0; l < three.counts.length; l++) {
      check(three.counts[l].isPoints && three.counts[l].count === levels[l].count, `${file}: three.js LOD${l} is Points with ${levels[l].count} points`);
    }
    check(three.sceneChildren === 1, `${file}: three.js scene shows LOD0 only`);
  }
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
}

main().catch((e) => {
  console.error(e);
  console.log(`${passed} passed, ${failed + 1} failed`);
  process.exit(1);
});
