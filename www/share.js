// Share links: the URL fragment carries the versioned, deflate-compressed scenario and the
// checksum of the result, `#v=1&s=<base64url(deflate-raw(scenario JSON))>&c=<checksum>`.
// Opening one re-solves deterministically and compares checksums. Plain functions with
// browser and Node streams only, so the same code is tested in Node.

export const LINK_VERSION = 1;
/** Largest scenario a link may expand to (bytes): a guard against decompression bombs. */
export const MAX_SCENARIO_BYTES = 1 << 20;

function toBase64Url(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) {
    s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  }
  return btoa(s).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}

function fromBase64Url(text) {
  if (!/^[A-Za-z0-9_-]*$/.test(text)) {
    throw new Error('the link is damaged (its scenario is not base64url)');
  }
  const b = atob(text.replace(/-/g, '+').replace(/_/g, '/') + '==='.slice((text.length + 3) % 4));
  return Uint8Array.from(b, (c) => c.charCodeAt(0));
}

async function pump(stream, limit) {
  const reader = stream.getReader();
  const chunks = [];
  let total = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    total += value.length;
    if (total > limit) {
      await reader.cancel();
      throw new Error(`the link's scenario expands past ${limit} bytes; refusing it`);
    }
    chunks.push(value);
  }
  const out = new Uint8Array(total);
  let at = 0;
  for (const c of chunks) { out.set(c, at); at += c.length; }
  return out;
}

/** The fragment (without '#') for a scenario text and its result checksum. */
export async function encodeLink(scenarioText, checksum) {
  const input = new Blob([new TextEncoder().encode(scenarioText)]).stream()
    .pipeThrough(new CompressionStream('deflate-raw'));
  const packed = await pump(input, Infinity);
  return `v=${LINK_VERSION}&s=${toBase64Url(packed)}&c=${checksum}`;
}

/** Parses a fragment; returns {scenario, checksum} or throws a message for the page. */
export async function decodeLink(fragment, limit = MAX_SCENARIO_BYTES) {
  const params = new URLSearchParams(fragment.replace(/^#/, ''));
  const v = Number(params.get('v'));
  if (!params.has('v') || !Number.isInteger(v)) throw new Error('the link has no version');
  if (v > LINK_VERSION) {
    throw new Error(`the link is from a newer studio (version ${v}; this one reads ` +
      `${LINK_VERSION})`);
  }
  if (v < 1) throw new Error(`the link has an unknown version ${v}`);
  const s = params.get('s');
  if (!s) throw new Error('the link carries no scenario');
  const checksum = params.get('c') || null;
  if (checksum !== null && !/^[0-9a-f]{16}$/.test(checksum)) {
    throw new Error('the link\'s checksum is damaged');
  }
  const bytes = fromBase64Url(s);
  let text;
  try {
    const out = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate-raw'));
    text = new TextDecoder('utf-8', { fatal: true }).decode(await pump(out, limit));
  } catch (err) {
    if (/expands past/.test(err.message)) throw err;
    throw new Error('the link is truncated or damaged (its scenario does not decompress)');
  }
  return { scenario: text, checksum };
}
