// The solver worker: loads the wasm package and answers one message at a time, so the page
// never blocks on geometry. Protocol (mirrored in main.js):
//   page -> worker  {type: 'build', id, rings, rise}
//   worker -> page  {type: 'ready', version}
//                   {type: 'model', id, positions, bars, triangles, barValues, checksum, counts, ms}
//                   {type: 'error', id, message}
import init, { version, build_test_surface } from '../pkg/spaceframe.js';

const ready = init().then(() => postMessage({ type: 'ready', version: version() }));

self.onmessage = async (event) => {
  const msg = event.data;
  try {
    await ready;
    if (msg.type !== 'build') throw new Error(`unknown message type ${JSON.stringify(msg.type)}`);
    const t0 = performance.now();
    const model = build_test_surface(msg.rings, msg.rise);
    const checksum = model.checksum();
    const positions = model.take_positions();
    const bars = model.take_bars();
    const triangles = model.take_triangles();
    const barValues = model.take_bar_lengths();
    model.free();
    const counts = { nodes: positions.length / 3, bars: bars.length / 2, faces: triangles.length / 3 };
    postMessage(
      { type: 'model', id: msg.id, positions, bars, triangles, barValues, checksum, counts, ms: performance.now() - t0 },
      [positions.buffer, bars.buffer, triangles.buffer, barValues.buffer],
    );
  } catch (err) {
    postMessage({ type: 'error', id: msg.id, message: String(err && err.message || err) });
  }
};
