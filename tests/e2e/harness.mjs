// Shared end-to-end harness: serves the studio on 127.0.0.1 (a free port) and launches
// the system Chromium through playwright-core (browser downloads are impossible here).
import { chromium } from 'playwright-core';
import { mkdirSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { PNG } from 'pngjs';
import { startServer } from '../../scripts/serve.mjs';

export const root = resolve(fileURLToPath(import.meta.url), '../../..');
export const artifacts = join(root, 'target', 'e2e');
mkdirSync(artifacts, { recursive: true });

export async function launch() {
  const server = await startServer(0);
  const url = `http://127.0.0.1:${server.address().port}/`;
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: [
      '--no-sandbox', '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--no-first-run', '--disable-quic', // playwright gives each launch a fresh, empty profile
    ],
  });
  return { server, browser, url, async close() { await browser.close(); server.close(); } };
}

/** Opens the studio and records console errors and page errors. */
export async function openStudio(browser, url) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  return { page, errors };
}

/** Pixel statistics of a PNG: luminance variance and the share of non-background pixels. */
export function pixelStats(pngBuffer) {
  const png = PNG.sync.read(pngBuffer);
  const { data, width, height } = png;
  const n = width * height;
  // The background is the most frequent colour.
  const freq = new Map();
  for (let i = 0; i < n; i += 7) {
    const key = (data[4 * i] << 16) | (data[4 * i + 1] << 8) | data[4 * i + 2];
    freq.set(key, (freq.get(key) || 0) + 1);
  }
  const top = [...freq.entries()].reduce((a, b) => (b[1] > a[1] ? b : a))[0];
  const bg = [top >> 16, (top >> 8) & 255, top & 255];
  let sum = 0, sum2 = 0, differ = 0;
  for (let i = 0; i < n; i++) {
    const [r, g, b] = [data[4 * i], data[4 * i + 1], data[4 * i + 2]];
    const y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    sum += y;
    sum2 += y * y;
    if (Math.abs(r - bg[0]) + Math.abs(g - bg[1]) + Math.abs(b - bg[2]) > 30) differ++;
  }
  const mean = sum / n;
  return { width, height, variance: sum2 / n - mean * mean, coverage: differ / n };
}
