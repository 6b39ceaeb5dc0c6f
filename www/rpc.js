// The page's side of the solver worker (protocol.js): one request at a time per id,
// progress callbacks, cancel (terminate and start afresh) and restart after a crash.
import { request } from './protocol.js';

// A solver in a module worker. onReady(version) once it has loaded; onFatal(message) when
// the worker crashed (it has been restarted by then); onFailure(message) if it cannot start.
export function createSolver({ onReady, onFatal, onFailure }) {
  let worker = null;
  let nextId = 1;
  const pending = new Map(); // id -> {resolve, reject, onProgress}
  const solver = { restarts: 0 };

  function start() {
    worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
    worker.onerror = (e) => onFailure(`worker: ${e.message || 'failed to start'}`);
    worker.onmessage = ({ data: msg }) => {
      if (msg.type === 'ready') { onReady(msg.version); return; }
      const p = pending.get(msg.id);
      if (!p) return;
      if (msg.type === 'progress') { p.onProgress?.(msg); return; }
      pending.delete(msg.id);
      if (msg.type !== 'error') { p.resolve(msg); return; }
      p.reject(new Error(msg.message));
      if (msg.fatal) { solver.restart('the solver crashed'); onFatal(msg.message); }
    };
  }

  // A fresh worker (after a cancel or a crash); requests still waiting are rejected.
  solver.restart = (why) => {
    worker.terminate();
    for (const p of pending.values()) p.reject(new Error(why));
    pending.clear();
    start();
    solver.restarts += 1;
  };

  // Sends a request (a protocol.js `request` message); resolves with its reply.
  solver.ask = (message, onProgress) => {
    const id = nextId++;
    return new Promise((resolve, reject) => {
      pending.set(id, { resolve, reject, onProgress });
      worker.postMessage({ ...message, id });
    });
  };

  solver.request = request;
  start();
  return solver;
}
