// A small static server for the studio: / -> www/, /pkg/ -> pkg/, /vendor/ -> the npm
// packages the page loads (meshoptimizer's decoder). Correct MIME types
// (application/wasm for streaming compilation), no caching, loopback only.
import { createServer } from 'node:http';
import { readFile, stat } from 'node:fs/promises';
import { extname, join, normalize, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(fileURLToPath(import.meta.url), '../..');
const types = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8', '.wasm': 'application/wasm', '.json': 'application/json',
  '.png': 'image/png', '.svg': 'image/svg+xml', '.glb': 'model/gltf-binary', '.gltf': 'model/gltf+json',
  '.csv': 'text/csv', '.ts': 'text/plain',
};

// URL prefixes served from other folders than www/ (the static site copies them, see
// scripts/build-site.sh).
export const mounts = { '/pkg/': 'pkg', '/vendor/': 'node_modules/meshoptimizer' };

export function startServer(port = 8080, host = '127.0.0.1') {
  const server = createServer(async (req, res) => {
    try {
      const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
      const prefix = Object.keys(mounts).find((p) => path.startsWith(p));
      const [base, rel] = prefix ? [mounts[prefix], path.slice(prefix.length)] : ['www', path.slice(1) || 'index.html'];
      const file = normalize(join(root, base, rel));
      if (!file.startsWith(join(root, base))) throw Object.assign(new Error('outside'), { code: 'ENOENT' });
      const info = await stat(file);
      if (!info.isFile()) throw Object.assign(new Error('not a file'), { code: 'ENOENT' });
      res.writeHead(200, { 'content-type': types[extname(file)] || 'application/octet-stream', 'cache-control': 'no-store' });
      res.end(await readFile(file));
    } catch (err) {
      res.writeHead(err.code === 'ENOENT' ? 404 : 500, { 'content-type': 'text/plain' });
      res.end(err.code === 'ENOENT' ? 'not found' : 'server error');
    }
  });
  return new Promise((ok, bad) => {
    server.once('error', bad);
    server.listen(port, host, () => ok(server));
  });
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  const port = Number(process.env.PORT || 8080);
  const server = await startServer(port);
  console.log(`spaceframe studio: http://127.0.0.1:${server.address().port}/`);
}
