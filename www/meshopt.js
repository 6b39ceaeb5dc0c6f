// Opening meshopt-compressed glTF (EXT_meshopt_compression): decode every compressed buffer
// view with meshoptimizer's decoder (npm `meshoptimizer`, served at vendor/), rewrite the
// file as a plain GLB (one BIN buffer, the extension removed) and hand that to the reader.
// Files without the extension pass through unchanged.

const EXT = 'EXT_meshopt_compression';
let decoder = null;

async function getDecoder() {
  if (!decoder) {
    const { MeshoptDecoder } = await import('./vendor/meshopt_decoder.mjs');
    await MeshoptDecoder.ready;
    decoder = MeshoptDecoder;
  }
  return decoder;
}

function parseGlb(bytes) {
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (bytes.byteLength < 20 || dv.getUint32(0, true) !== 0x46546c67) return null; // 'glTF'
  const jsonLength = dv.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength)));
  let bin = null;
  const at = 20 + jsonLength;
  if (at + 8 <= bytes.byteLength && dv.getUint32(at + 4, true) === 0x004e4942) { // 'BIN'
    bin = bytes.subarray(at + 8, at + 8 + dv.getUint32(at, true));
  }
  return { json, bin };
}

function packGlb(json, bin) {
  const enc = new TextEncoder().encode(JSON.stringify(json));
  const jsonLen = Math.ceil(enc.length / 4) * 4;
  const binLen = Math.ceil(bin.length / 4) * 4;
  const out = new Uint8Array(12 + 8 + jsonLen + 8 + binLen);
  const dv = new DataView(out.buffer);
  dv.setUint32(0, 0x46546c67, true); dv.setUint32(4, 2, true); dv.setUint32(8, out.length, true);
  dv.setUint32(12, jsonLen, true); dv.setUint32(16, 0x4e4f534a, true); // 'JSON'
  out.fill(0x20, 20, 20 + jsonLen); out.set(enc, 20);
  dv.setUint32(20 + jsonLen, binLen, true); dv.setUint32(24 + jsonLen, 0x004e4942, true);
  out.set(bin, 28 + jsonLen);
  return out;
}

/** Returns GLB bytes without meshopt compression (the input itself when it has none). */
export async function decodeMeshopt(input) {
  const bytes = input instanceof Uint8Array ? input : new Uint8Array(input);
  const glb = parseGlb(bytes);
  if (!glb || !(glb.json.extensionsUsed || []).includes(EXT)) return input;
  if (!glb.bin) throw new Error(`${EXT}: the file has no BIN chunk to decode`);
  const d = await getDecoder();
  const { json } = glb;
  // Lay every view out in a new buffer: decoded views, then the plain ones copied.
  const views = json.bufferViews || [];
  let size = 0;
  const offsets = views.map((v) => {
    const o = Math.ceil(size / 8) * 8;
    size = o + v.byteLength;
    return o;
  });
  const out = new Uint8Array(Math.ceil(size / 8) * 8);
  views.forEach((v, i) => {
    const ext = (v.extensions || {})[EXT];
    if (ext) {
      if (ext.buffer !== 0) {
        throw new Error(`${EXT}: bufferView ${i} reads buffer ${ext.buffer}, not the BIN chunk`);
      }
      const src = glb.bin.subarray(ext.byteOffset || 0, (ext.byteOffset || 0) + ext.byteLength);
      const target = out.subarray(offsets[i], offsets[i] + ext.count * ext.byteStride);
      d.decodeGltfBuffer(target, ext.count, ext.byteStride, src, ext.mode, ext.filter || 'NONE');
      delete v.extensions[EXT];
      if (!Object.keys(v.extensions).length) delete v.extensions;
    } else {
      if (v.buffer !== 0) {
        throw new Error(`bufferView ${i} reads buffer ${v.buffer}, not the BIN chunk`);
      }
      out.set(glb.bin.subarray(v.byteOffset || 0, (v.byteOffset || 0) + v.byteLength), offsets[i]);
    }
    v.buffer = 0;
    v.byteOffset = offsets[i];
  });
  json.buffers = [{ byteLength: out.length }];
  json.extensionsUsed = json.extensionsUsed.filter((e) => e !== EXT);
  json.extensionsRequired = (json.extensionsRequired || []).filter((e) => e !== EXT);
  if (!json.extensionsRequired.length) delete json.extensionsRequired;
  return packGlb(json, out).buffer;
}
