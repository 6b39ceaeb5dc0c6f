// Files in and out of the page: a model downloaded within the studio's size limit, and a
// blob saved as a file.
import { model_limit_bytes, check_model_size } from './pkg/spaceframe.js';

/**
 * A download's body, refused from its stated length, or stopped as soon as it streams past
 * the studio's limit (a server may send no length, or a wrong one); either way the download
 * is aborted (`abort`, its AbortController), so nothing more is fetched.
 */
export async function readCapped(res, abort) {
  const limit = model_limit_bytes();
  const chunks = [];
  let total = Number(res.headers.get('content-length') || 0);
  try {
    check_model_size(total);
    const reader = res.body.getReader();
    for (total = 0; ;) {
      const { done, value } = await reader.read();
      if (done) break;
      total += value.byteLength;
      if (total > limit) check_model_size(total);
      chunks.push(value);
    }
  } catch (err) {
    abort.abort();
    throw err;
  }
  const out = new Uint8Array(total);
  let at = 0;
  for (const c of chunks) { out.set(c, at); at += c.byteLength; }
  return out.buffer;
}

/** Saves `blob` as the file `name` (the browser's download). */
export function download(name, blob) {
  const href = URL.createObjectURL(blob);
  const a = Object.assign(document.createElement('a'), { href, download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(href), 10_000);
}
