// Validates glTF/GLB files with the Khronos glTF-Validator (npm gltf-validator) and prints
// one JSON summary per file; exits non-zero if any file has errors or warnings.
// usage: node scripts/validate-gltf.mjs FILE.glb [...]
import { readFile } from 'node:fs/promises';
import validator from 'gltf-validator';

export async function validate(path) {
  const bytes = new Uint8Array(await readFile(path));
  const report = await validator.validateBytes(bytes, { maxIssues: 100, writeTimestamp: false });
  return report;
}

if (import.meta.url === `file://${process.argv[1]}`) {
  let bad = 0;
  for (const path of process.argv.slice(2)) {
    const r = await validate(path);
    const { numErrors, numWarnings, numInfos, numHints, messages } = r.issues;
    console.log(JSON.stringify({ path, numErrors, numWarnings, numInfos, numHints, messages: messages.slice(0, 20) }));
    if (numErrors || numWarnings) bad++;
  }
  process.exit(bad ? 1 : 0);
}
