/* The course's replay player: a stored robot motion in a WebGL view.
 *
 * robots/replay.py writes, for each replay, a <div class="dq8-replay"> holding
 * its data as JSON (its fields are listed in the docstring of robots/replay.py:
 * the poses of every drawn frame of every run, the scene, the view, and the
 * optional parameter and plot) and a call DQ8Replay.mount(div). The player is
 * loaded once per page, with the three.js bundle it draws with
 * (window.DQ8_THREE, three-bundle.min.js); robots/replay.py's library_source
 * puts its parts, in LIBRARY_FILES's order, into one function:
 *
 *   replay-scene.js   the three.js world, the camera, the colours, the drawing
 *   replay-input.js   what the wheel, a touch and a key do (the page's scroll
 *                     and the keyboard: every rule in one place)
 *   replay-plot.js    the time series under the view
 *   replay-sweep.js   the slider that picks the run of a sweep
 *   replay.js         this file: the data, the page's elements, playback, and
 *                     DQ8Replay.mount, which starts a replay when it comes
 *                     near the view
 *
 * Playback follows the wall clock: the frame shown is the one whose simulated
 * time has elapsed since Play, so a replay plays in real time. A sweep has a
 * second slider that picks the run and keeps the time; a plot under the view
 * shows the run's time series with a cursor at the time.
 */
const STYLE = `
.dq8-replay { margin: 0.5em 0 1em; max-width: 720px; }
/* The player's parts are never the browser's scroll anchor (overflow-anchor):
   a jump (a link, scrollIntoView) that puts a replay at the top of the view
   made its description the anchor, and when the replay started, its view went
   in above that paragraph, which the browser kept in place: the view ended
   above the screen (tests/browser/test_jumps.py). The anchor is now the
   replay itself, whose top stays where the jump put it. */
.dq8-replay > * { overflow-anchor: none; }
.dq8-replay-view { position: relative; width: 100%; aspect-ratio: 4 / 3;
  border: 1px solid var(--dq8-replay-border, #d0d7de); border-radius: 4px; overflow: hidden; }
.dq8-replay-view canvas { display: block; width: 100% !important; height: 100% !important;
  touch-action: pan-x pan-y; }
.dq8-replay-hint { position: absolute; left: 50%; bottom: 10px; transform: translateX(-50%);
  padding: 0.3em 0.8em; border-radius: 4px; background: rgba(0, 0, 0, 0.72); color: #fff;
  font: 13px/1.3 system-ui, sans-serif; white-space: nowrap; pointer-events: none;
  opacity: 0; transition: opacity 0.2s; }
.dq8-replay-hint.dq8-shown { opacity: 1; }
.dq8-replay canvas:focus-visible { outline: 3px solid #0969da; outline-offset: -3px; }
.dq8-replay-labels { position: absolute; inset: 0; pointer-events: none; overflow: hidden; }
.dq8-replay-labels span { position: absolute; font: 12px/1.2 system-ui, sans-serif;
  transform: translate(6px, -50%); white-space: nowrap; }
.dq8-replay-title { position: absolute; top: 6px; left: 8px; font: 600 13px/1.3 system-ui, sans-serif;
  pointer-events: none; }
.dq8-replay-controls, .dq8-replay-parameter { display: flex; flex-wrap: wrap; align-items: center;
  gap: 0.5em; margin-top: 0.4em; font: 14px/1.4 system-ui, sans-serif; }
.dq8-replay-controls button { font: inherit; min-width: 4.8em; padding: 0.2em 0.6em;
  border: 1px solid currentColor; border-radius: 4px; background: transparent; color: inherit;
  cursor: pointer; }
.dq8-replay button:focus-visible, .dq8-replay input:focus-visible {
  outline: 3px solid #0969da; outline-offset: 2px; }
.dq8-replay input[type=range] { flex: 1 1 10em; min-width: 8em; }
.dq8-replay-controls output, .dq8-replay-parameter output { font-variant-numeric: tabular-nums;
  min-width: 7.5em; }
.dq8-replay-parameter label { font-weight: 600; min-width: 4.8em; }
.dq8-replay-plot { margin-top: 0.4em; font: 12px/1.3 system-ui, sans-serif; }
.dq8-replay-legend { display: flex; flex-wrap: wrap; gap: 0.3em 1em; margin-bottom: 0.2em; }
.dq8-replay-legend b { font-weight: 600; }
.dq8-replay-swatch { display: inline-block; width: 1.6em; margin-right: 0.35em;
  vertical-align: middle; border-top: 3px solid; }
.dq8-replay-swatch.dq8-replay-mark { border-top-style: dashed; border-top-width: 2px; }
.dq8-replay-zoom { font: inherit; margin: 0 0 0.3em; padding: 0.1em 0.6em; border: 1px solid currentColor;
  border-radius: 4px; background: transparent; color: inherit; cursor: pointer; }
.dq8-replay-zoom[aria-pressed=true] { background: var(--dq8-replay-border, #d0d7de); color: #000; }
.dq8-replay-plot-box { position: relative; width: 100%; height: ${PLOT_HEIGHT}px;
  border: 1px solid var(--dq8-replay-border, #d0d7de); border-radius: 4px; overflow: hidden; }
.dq8-replay-plot-box canvas { display: block; width: 100%; height: 100%; }
.dq8-replay-cursor { position: absolute; left: 0; width: 2px; pointer-events: none;
  will-change: transform; }
.dq8-replay-description { font-size: 0.9em; margin: 0.4em 0 0; }
.dq8-replay-keys { font-size: 0.85em; margin: 0.2em 0 0; opacity: 0.85; }
`;

// ------------------------------------------------------------ the data --
// 16-bit codes, deflated (zlib) and in base64: the browser's own
// DecompressionStream inflates them.
async function unpack(base64) {
  const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
  return new Uint16Array(await new Response(stream).arrayBuffer());
}

// One run's numbers, from its codes (robots/replay.py, "encoding").
async function decodeRun(run, data) {
  const encoding = data.encoding;
  const [codes, pathCodes, seriesCodes] = await Promise.all(
    [run.poses, run.path, run.series].map((text) => (text ? unpack(text) : null)));
  const poses = new Float32Array(codes.length);
  for (let i = 0; i < codes.length; i++) {
    const c = i % 7;
    poses[i] = c < 3 ? encoding.position_offset[c] + encoding.position_step[c] * codes[i]
                     : encoding.rotation_offset + encoding.rotation_step * codes[i];
  }
  const path = new Float32Array(pathCodes.length);
  for (let i = 0; i < pathCodes.length; i++) {
    path[i] = encoding.position_offset[i % 3] + encoding.position_step[i % 3] * pathCodes[i];
  }
  const series = [];
  if (data.plot) {
    const n = data.samples;
    data.plot.series.forEach((_, k) => series.push(Float32Array.from(
      seriesCodes.subarray(k * n, (k + 1) * n), (c) => data.plot.offset + data.plot.step * c)));
  }
  return {poses, path, series, description: run.description};
}

// ---------------------------------------------------------- the page --
function pageIsDark() {
  const html = document.documentElement;
  if (html.dataset.theme) return html.dataset.theme === "dark";          // pydata-sphinx-theme
  if (document.body && document.body.dataset.jpThemeLight)                // JupyterLab
    return document.body.dataset.jpThemeLight === "false";
  return false;
}

function element(tag, attributes, parent) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes || {})) {
    if (key === "text") node.textContent = value;
    else node.setAttribute(key, value);
  }
  if (parent) parent.appendChild(node);
  return node;
}

// ---------------------------------------------------------- the player --
class Player {
  constructor(root, data, runs) {
    this.root = root;
    this.data = data;
    this.frames = data.frames;
    this.runs = runs;
    this.run = data.parameter ? data.parameter.initial : 0;
    this.poses = this.runs[this.run].poses;
    this.frame = 0;
    this.playing = false;
    this.rendered = 0;          // frames drawn: the tests read the frame rate from it
    this.drawable = false;      // once its shaders are compiled (start, below)
    this.buildDom();
    this.applyTheme();
    this.resize();
    this.showRun(this.run);
    new ResizeObserver(() => { this.keepDescriptionMargin(); this.resize(); }).observe(this.view);
    const watch = new MutationObserver(() => this.applyTheme());
    watch.observe(document.documentElement, {attributes: true, attributeFilter: ["data-theme"]});
    if (document.body) watch.observe(document.body, {attributes: true, attributeFilter: ["data-jp-theme-light"]});
  }

  // What the tests and the benchmark read.
  get camera() { return this.scene.camera; }
  get renderer() { return this.scene.renderer; }
  get canvas() { return this.scene.canvas; }
  get orbit() { return this.input.orbit; }
  get palette() { return this.scene.palette; }
  get runSlider() { return this.sweep ? this.sweep.slider : null; }

  buildDom() {
    const root = this.root, data = this.data;
    const description = this.description = root.querySelector(".dq8-replay-description");
    this.view = element("div", {class: "dq8-replay-view"});
    root.insertBefore(this.view, root.firstChild);
    this.scene = new Scene(this, this.view);
    const canvas = this.canvas;
    canvas.setAttribute("tabindex", "0");
    canvas.setAttribute("role", "img");
    canvas.setAttribute("aria-label", data.alt);
    canvas.setAttribute("aria-describedby", description.id);
    const controls = element("div", {class: "dq8-replay-controls", role: "group",
                                     "aria-label": "Replay controls"});
    this.view.after(controls);
    this.playButton = element("button", {type: "button", class: "dq8-replay-play", text: "Play"}, controls);
    this.playButton.addEventListener("click", () => (this.playing ? this.pause() : this.play()));
    this.slider = element("input", {type: "range", min: "0", max: String(this.frames - 1), step: "1",
                                    value: "0", class: "dq8-replay-slider",
                                    "aria-label": "Simulated time"}, controls);
    this.slider.addEventListener("input", () => { this.pause(); this.setFrame(Number(this.slider.value)); });
    this.clock = element("output", {class: "dq8-replay-time", "aria-live": "off"}, controls);
    const reset = element("button", {type: "button", class: "dq8-replay-reset", text: "Reset view"}, controls);
    reset.addEventListener("click", () => this.resetView());
    let last = controls;
    if (data.parameter) {
      this.sweep = new Sweep(this, controls, description);
      last = this.sweep.row;
    }
    if (data.plot) {
      this.plot = new Plot(this, null);
      last.after(this.plot.figure);
    }
    this.input = new Input(this);      // last: it gives the controls their keys
  }

  applyTheme() {
    this.scene.applyTheme(this.root);
    if (this.plot) this.plot.draw();
    this.requestRender();
  }

  resize() {
    this.scene.resize();
    if (this.plot) this.plot.draw();
    this.requestRender();
  }

  // A link to the replay names its description (robots/replay.py gives it
  // the id), which now sits under the view: its scroll margin is the player
  // above it, so that the browser, which keeps a link's target in view while
  // the page loads, keeps the whole replay in view (tests/browser/
  // test_jumps.py). Read as the view's size is reported, after layout and
  // before anything is drawn: no layout is forced.
  keepDescriptionMargin() {
    const above = this.description.getBoundingClientRect().top - this.root.getBoundingClientRect().top;
    if (this.description.style.scrollMarginTop === `${above}px`) return;
    this.description.style.scrollMarginTop = `${above}px`;
    window.DQ8Anchor?.keep?.();      // book/_static/dq8.js: a link's jump to it, held
  }

  resetView() {
    this.input.resetView();
  }

  showRun(index) {
    this.run = index;
    const run = this.runs[index];
    this.poses = run.poses;
    this.scene.showPath(run.path);
    if (this.sweep) this.sweep.show(index);
    if (this.plot) this.plot.draw();
    this.setFrame(this.frame);
  }

  setRun(index) {
    this.showRun(index);
    this.render();          // now: switching redraws at once, not on the next frame
  }

  timeOf(frame) {
    return this.data.t0 + frame * this.data.interval_ms / 1000;
  }

  // ------------------------------------------------------------ a frame --
  setFrame(frame) {
    this.frame = frame;
    this.scene.pose(this.poses, frame);
    this.slider.value = String(frame);
    const time = `t = ${this.timeOf(frame).toFixed(2)} s`;
    this.clock.textContent = time;
    this.slider.setAttribute("aria-valuetext", time);
    if (this.plot) this.plot.setTime(this.timeOf(frame));
    this.requestRender();
  }

  step(by) {
    this.pause();
    this.setFrame(Math.min(this.frames - 1, Math.max(0, this.frame + by)));
  }

  play() {
    if (this.frame >= this.frames - 1) this.setFrame(0);
    this.playing = true;
    this.playButton.textContent = "Pause";
    this.startedAt = performance.now() - this.frame * this.data.interval_ms;
    const from = this.frame;
    const step = () => {
      if (!this.playing) return;
      // The frame due now, by the clock, not by the animation frame's own
      // time: on a loaded machine that time can be far behind (a frame
      // late on the screen would show a frame later still) or precede the
      // call to play() (never show a frame before the one Play started from).
      const elapsed = performance.now() - this.startedAt;
      const frame = Math.max(from, Math.floor(elapsed / this.data.interval_ms));
      if (frame >= this.frames) {            // the end: stop on the last frame
        this.setFrame(this.frames - 1);
        this.pause();
        return;
      }
      if (frame !== this.frame) this.setFrame(frame);
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  }

  pause() {
    this.playing = false;
    this.playButton.textContent = "Play";
  }

  // ---------------------------------------------------------- rendering --
  requestRender() {
    this.dirty = true;
    if (this.renderQueued) return;
    this.renderQueued = true;
    requestAnimationFrame(() => { this.renderQueued = false; if (this.dirty) this.render(); });
  }

  render() {
    if (!this.drawable) { this.dirty = true; return; }
    this.dirty = false;
    this.scene.render();
    this.rendered += 1;
    // WebGL has drawn: the page may hide the replay's still keyframes (the
    // lead's .dq8-keyframes strip, for print and for browsers without WebGL).
    if (this.rendered === 1) this.root.classList.add("dq8-live");
  }
}

// ------------------------------------------------------------ starting --
// A replay starts (its data unpacked, its scene built, its first frame drawn)
// when it comes within a screen's height of the view, and one at a time: a
// long page loads without building every replay at once (book/performance.md).
const NEAR_VIEW = "100% 0px";
let queue = Promise.resolve();
let nearView = null;

function say(root, text) {
  const message = element("p", {class: "dq8-replay-error", text});
  root.insertBefore(message, root.querySelector(".dq8-replay-description"));
}

const nextTask = () => new Promise((resolve) => setTimeout(resolve, 0));


// No WebGL: the view and its controls go, and the class shows the replay's
// strip of keyframes where the book put one (book/_ext/keyframes.py, dq8-keyframes.css).
function withoutWebGL(root, why) {
  root.classList.add("dq8-no-webgl");
  root.querySelectorAll(".dq8-replay-view, .dq8-replay-controls").forEach((node) => node.remove());
  const strip = root.querySelector(".dq8-keyframes") ? "Its keyframes show the motion; " : "";
  say(root, `This browser cannot draw the replay (WebGL is not available${why}). ${strip}` +
            "the text below describes it.");
}

function start(root) {
  if (!root.dq8Starting) {
    root.dq8Starting = queue = queue.then(async () => {
      const data = JSON.parse(root.querySelector("script.dq8-replay-data").textContent);
      const runs = await Promise.all(data.runs.map((run) => decodeRun(run, data)));
      await nextTask();              // the scene is built in a task of its own
      let player;
      try {
        player = new Player(root, data, runs);
        // Each step in a task of its own (a long page keeps answering):
        // the scene built, its shaders compiled, then its first frame.
        await player.scene.compile();
      } catch (error) {
        withoutWebGL(root, `: ${error.message}`);
        return null;
      }
      player.drawable = true;
      player.requestRender();
      root.dq8Player = player;
      window.DQ8Replay.players = [...document.querySelectorAll("div.dq8-replay")]
        .map((div) => div.dq8Player).filter(Boolean);
      return player;
    });
    root.dq8Start(root.dq8Starting);
  }
  return root.dq8Starting;
}

window.DQ8Replay = {
  players: [],      // in the order of the page, once each has started
  // Shows the replay in `root` once it comes near the view; the promise it
  // returns gives its player then (null if this browser cannot show it).
  mount(root) {
    if (root.dq8Started) return root.dq8Started;
    root.dq8Started = new Promise((resolve) => { root.dq8Start = resolve; });
    if (!document.getElementById("dq8-replay-style")) {
      element("style", {id: "dq8-replay-style", text: STYLE}, document.head);
    }
    root.querySelectorAll(".dq8-replay-waiting").forEach((node) => node.remove());
    if (typeof DecompressionStream === "undefined") {
      say(root, "This browser cannot unpack the replay (it lacks DecompressionStream: Chrome 80, "
                + "Firefox 113, Safari 16.4 and later have it). The text below describes the motion.");
      root.dq8Start(null);
      return root.dq8Started;
    }
    if (!webglProbe().available) {           // known at once: the strip shows without waiting for the view
      withoutWebGL(root, "");
      root.dq8Start(null);
      return root.dq8Started;
    }
    if (!nearView) {
      nearView = new IntersectionObserver((entries) => {
        for (const entry of entries) {
          if (!entry.isIntersecting) continue;
          nearView.unobserve(entry.target);
          start(entry.target);
        }
      }, {rootMargin: NEAR_VIEW});
    }
    nearView.observe(root);
    return root.dq8Started;
  },
  // Starts it now, near the view or not (the tests and the benchmark).
  start(root) {
    this.mount(root);
    if (nearView) nearView.unobserve(root);
    return start(root);
  },
};
// Replays whose output came before the one that carries the player (a
// notebook's outputs reordered) wait for it: robots/replay.py, write_html.
for (const root of window.DQ8ReplayWaiting || []) window.DQ8Replay.mount(root);
window.DQ8ReplayWaiting = [];
