// Loads .glb files (without textures) with three.js's GLTFLoader under Node and prints, per file,
// one JSON line: every mesh with its vertex count, attribute names and whether its material turns
// on vertexColors. Usage: node three_load.mjs FILE.glb...   Exit status 2 when three is missing.
import fs from 'fs';

let GLTFLoader;
try {
  ({GLTFLoader} = await import('three/examples/jsm/loaders/GLTFLoader.js'));
} catch (e) {
  console.error('CANOPY_NO_NODE: three is not installed here (scripts/install-deps installs it)');
  process.exit(2);
}

function parse(bytes) {
  return new Promise((resolve, reject) => new GLTFLoader().parse(bytes, '', resolve, reject));
}

for (const file of process.argv.slice(2)) {
  const b = fs.readFileSync(file);
  try {
    const gltf = await parse(b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength));
    const meshes = [];
    gltf.scene.traverse((o) => {
      if (!o.isMesh) return;
      meshes.push({
        name: o.name,
        vertices: o.geometry.attributes.position.count,
        attributes: Object.keys(o.geometry.attributes).sort(),
        vertexColors: !!o.material.vertexColors,
      });
    });
    console.log(JSON.stringify({file, meshes}));
  } catch (e) {
    console.log(JSON.stringify({file, failure: String(e && e.message ? e.message : e)}));
  }
}
