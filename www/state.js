// The studio's state, in one object, and the undo/redo history of scenarios. No DOM here:
// main.js reads and writes this, the panels show it.

/** What is on screen and where it came from. */
export function createState() {
  return {
    current: null, // the model on screen: typed arrays + report
    previous: null, // the variant before it, for the displacement comparison
    scenarioText: null, // the scenario the model on screen came from (with edits applied)
    baseText: null, // the preset (or shared) scenario that the edit controls apply to
    stageView: null, // another stage on screen instead of the frame (its buffers)
    runSerial: 0, // the newest run: an older one that finishes later is never drawn
    steps: [], // the pipeline's step labels, from the library (pipeline::Step::ALL)
    history: createHistory(),
  };
}

/**
 * Undo and redo over scenario texts. `record(now)` keeps the scenario a new one replaces
 * (and forgets what was undone); `undo(now)` and `redo(now)` return the scenario to go to,
 * keeping `now` on the other side, or null when there is none.
 */
export function createHistory() {
  const back = [];
  const ahead = [];
  const travel = (from, to, now) => {
    if (!from.length) return null;
    to.push(now);
    return from.pop();
  };
  return {
    record(now) {
      if (now === null) return;
      back.push(now);
      ahead.length = 0;
    },
    undo: (now) => travel(back, ahead, now),
    redo: (now) => travel(ahead, back, now),
    get canUndo() { return back.length > 0; },
    get canRedo() { return ahead.length > 0; },
  };
}
