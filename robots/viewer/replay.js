/* The course's replay player: a stored robot motion in a WebGL view.
 *
 * robots/replay.py writes, for each replay, a <div class="dq8-replay"> holding
 * its data as JSON (its fields are listed in the docstring of robots/replay.py:
 * the poses of every drawn frame of every run, the scene, the view, and the
 * optional parameter and plot) and a call DQ8Replay.mount(div). This file and
 * the three.js bundle it draws with (window.DQ8_THREE, three-bundle.min.js)
 * are loaded once per page. Playback follows the wall clock: the frame shown
 * is the one whose simulated time has elapsed since Play, so a replay plays in
 * real time. A sweep has a second slider that picks the run and keeps the time;
 * a plot under the view shows the run's time series with a cursor at the time.
 */
(function () {
  "use strict";
  if (window.DQ8Replay) return;   // loaded twice on one page: keep the first
  const T = window.DQ8_THREE;

  // Colours by name, for a light and for a dark page.
  const PALETTES = {
    light: {
      background: "#ffffff", text: "#1f2328", link: "#30363d", joint: "#2f6fdf",
      tool: "#9a6700", grid: "#d0d7de", grid_major: "#afb8c1", path: "#8c959f",
      axes: ["#d1242f", "#1a7f37", "#0969da"],
      orange: "#e16f24", red: "#cf222e", green: "#1a7f37", blue: "#0969da",
      purple: "#8250df", grey: "#6e7781",
    },
    dark: {
      background: "#16191f", text: "#e6edf3", link: "#c9d1d9", joint: "#6ea8fe",
      tool: "#e3b341", grid: "#30363d", grid_major: "#484f58", path: "#8b949e",
      axes: ["#ff7b72", "#56d364", "#79c0ff"],
      orange: "#ffa657", red: "#ff7b72", green: "#56d364", blue: "#79c0ff",
      purple: "#d2a8ff", grey: "#8b949e",
    },
  };
  const PLOT_HEIGHT = 150;                                     // CSS pixels
  const PLOT_MARGIN = {left: 56, right: 12, top: 10, bottom: 26};
  const STYLE = `
.dq8-replay { margin: 0.5em 0 1em; max-width: 720px; }
.dq8-replay-view { position: relative; width: 100%; aspect-ratio: 4 / 3;
  border: 1px solid var(--dq8-replay-border, #d0d7de); border-radius: 4px; overflow: hidden; }
.dq8-replay-view canvas { display: block; width: 100% !important; height: 100% !important;
  touch-action: none; }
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

  function colour(palette, name) {
    return palette[name] || name;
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

  // A parameter's name: "_x" drawn as a subscript; read aloud without "_".
  function writeName(node, name) {
    const [base, sub] = name.split(/_(.*)/s);
    node.append(base);
    if (sub) element("sub", {text: sub}, node);
  }
  const spoken = (name) => name.replace("_", "");

  function hasWebGL() {
    const canvas = document.createElement("canvas");
    return Boolean(canvas.getContext("webgl2") || canvas.getContext("webgl"));
  }

  // Software WebGL (SwiftShader, llvmpipe) pays for multisampling on the CPU,
  // several milliseconds a frame (book/performance.md): draw without it there.
  let softwareWebGL = null;
  function isSoftwareWebGL() {
    if (softwareWebGL === null) {
      const gl = document.createElement("canvas").getContext("webgl2");
      const info = gl && gl.getExtension("WEBGL_debug_renderer_info");
      const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
      softwareWebGL = /swiftshader|llvmpipe|softpipe|software/i.test(name);
    }
    return softwareWebGL;
  }

  // Round tick values (1, 2 or 5 times a power of ten) covering [low, high].
  function ticks(low, high, count) {
    const raw = (high - low) / count, power = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw) || 10 * power;
    const values = [];
    for (let v = Math.ceil(low / step - 1e-9) * step; v <= high + 1e-9 * step; v += step) {
      values.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    }
    return values;
  }
  const short = (v) => String(Number(v.toPrecision(3)));

  // -------------------------------------------- the scene, item by item --
  // One builder for each kind of robots/replay.py's scene types.
  const BUILDERS = {
    target(player, item) {
      const marker = new T.Mesh(new T.SphereGeometry(player.data.sizes.marker, 16, 12),
                                player.themedMaterial(T.MeshLambertMaterial, item.color));
      marker.position.set(...item.at);
      player.scene.add(marker);
    },
    plane(player, item) {
      const geometry = new T.PlaneGeometry(item.size[0], item.size[1]);
      const basis = new T.Matrix4().makeBasis(new T.Vector3(...item.u), new T.Vector3(...item.v),
                                               new T.Vector3(...item.normal));
      const group = new T.Group();
      group.add(new T.Mesh(geometry, player.translucent(item.color, 0.22)));
      group.add(player.outline(geometry, item.color));
      group.quaternion.setFromRotationMatrix(basis);
      group.position.set(...item.centre);
      player.scene.add(group);
      if (item.normal_length > 0) {   // the normal, towards the allowed side
        const end = item.centre.map((x, k) => x + item.normal_length * item.normal[k]);
        player.addSegment(item.centre, end, item.color);
      }
    },
    box(player, item) {
      const geometry = new T.BoxGeometry(...item.size);
      const group = new T.Group();
      group.add(new T.Mesh(geometry, player.translucent(item.color, 0.15)));
      group.add(player.outline(geometry, item.color));
      group.position.set(...item.centre);
      player.scene.add(group);
    },
    sphere(player, item) {
      const sphere = new T.Mesh(new T.SphereGeometry(item.radius, 32, 16),
                                player.translucent(item.color, 0.28));
      sphere.position.set(...item.centre);
      player.scene.add(sphere);
      const size = Math.min(item.radius * 0.15, player.data.sizes.marker * 0.5);
      const centre = new T.Mesh(new T.SphereGeometry(size, 8, 6),
                                player.themedMaterial(T.MeshLambertMaterial, item.color));
      centre.position.set(...item.centre);
      player.scene.add(centre);
    },
    segment(player, item) {
      player.addSegment(item.start, item.end, item.color);
    },
  };

  // ------------------------------------------------------------ the plot --
  // The runs' time series against the simulated time, a cursor at the frame
  // shown, the marks (limits, safe distances) dashed.
  class Plot {
    constructor(player, parent) {
      const spec = this.spec = player.data.plot;
      this.player = player;
      this.figure = element("div", {class: "dq8-replay-plot"}, parent);
      const legend = element("div", {class: "dq8-replay-legend", "aria-hidden": "true"}, this.figure);
      element("b", {text: spec.label}, legend);
      this.swatches = [];
      const entry = (text, colourName, mark) => {
        const item = element("span", {}, legend);
        const swatch = element("span", {class: "dq8-replay-swatch" + (mark ? " dq8-replay-mark" : "")}, item);
        item.append(text);
        this.swatches.push([swatch, colourName]);
      };
      spec.series.forEach((name, k) => entry(name, spec.colors[k], false));
      spec.marks.forEach((mark) => entry(`${mark.label} (${short(mark.value)})`, "text", true));
      this.box = element("div", {class: "dq8-replay-plot-box"}, this.figure);
      this.canvas = element("canvas", {class: "dq8-replay-plot-canvas", role: "img"}, this.box);
      this.cursor = element("div", {class: "dq8-replay-cursor", "aria-hidden": "true"}, this.box);
      this.t0 = player.data.t0;
      this.t1 = player.data.t0 + (player.data.samples - 1) * player.data.sample_ms / 1000;
      this.cursorX = null;
    }

    // Its size is read once per draw (a resize, a run, a theme), never while
    // playing: a layout read after the frame's writes would force a layout
    // of the whole page (book/performance.md).
    area() {
      const width = this.width, height = PLOT_HEIGHT;
      return {width, height, left: PLOT_MARGIN.left, right: width - PLOT_MARGIN.right,
              top: PLOT_MARGIN.top, bottom: height - PLOT_MARGIN.bottom};
    }

    xOf(t) {
      const a = this.area();
      return a.left + (t - this.t0) / (this.t1 - this.t0) * (a.right - a.left);
    }

    yOf(value) {
      const a = this.area(), [low, high] = this.spec.range;
      return a.bottom - (value - low) / (high - low) * (a.bottom - a.top);
    }

    draw() {
      this.width = Math.max(1, this.box.clientWidth);
      const player = this.player, p = player.palette, a = this.area(), spec = this.spec;
      const ratio = Math.min(window.devicePixelRatio || 1, 2);
      this.canvas.width = Math.round(a.width * ratio);
      this.canvas.height = Math.round(a.height * ratio);
      const g = this.canvas.getContext("2d");
      g.setTransform(ratio, 0, 0, ratio, 0, 0);
      g.fillStyle = p.background;
      g.fillRect(0, 0, a.width, a.height);
      g.font = "11px system-ui, sans-serif";
      g.lineWidth = 1;
      // Grid and tick labels.
      g.fillStyle = p.text;
      g.strokeStyle = p.grid;
      g.textAlign = "right";
      g.textBaseline = "middle";
      for (const v of ticks(spec.range[0], spec.range[1], 4)) {
        const y = Math.round(this.yOf(v)) + 0.5;
        g.beginPath(); g.moveTo(a.left, y); g.lineTo(a.right, y); g.stroke();
        g.fillText(short(v), a.left - 6, y);
      }
      g.textAlign = "center";
      g.textBaseline = "top";
      for (const t of ticks(this.t0, this.t1, 6)) {
        const x = Math.round(this.xOf(t)) + 0.5;
        g.beginPath(); g.moveTo(x, a.top); g.lineTo(x, a.bottom); g.stroke();
        g.fillText(short(t), x, a.bottom + 5);
      }
      g.textAlign = "left";
      g.fillText("t [s]", 4, a.bottom + 5);
      g.strokeStyle = p.grid_major;
      g.strokeRect(a.left + 0.5, a.top + 0.5, a.right - a.left, a.bottom - a.top);
      // The marks and the series, cut off at the plot's edge.
      g.save();
      g.beginPath(); g.rect(a.left, a.top, a.right - a.left, a.bottom - a.top); g.clip();
      g.setLineDash([5, 4]);
      g.strokeStyle = p.text;
      g.lineWidth = 1.5;
      for (const mark of spec.marks) {
        const y = this.yOf(mark.value);
        g.beginPath(); g.moveTo(a.left, y); g.lineTo(a.right, y); g.stroke();
      }
      g.setLineDash([]);
      g.lineWidth = 2;
      const run = player.runs[player.run], dt = player.data.sample_ms / 1000;
      run.series.forEach((values, k) => {
        g.strokeStyle = colour(p, spec.colors[k]);
        g.beginPath();
        values.forEach((v, i) => {
          const x = this.xOf(this.t0 + i * dt), y = this.yOf(v);
          if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
        });
        g.stroke();
      });
      g.restore();
      for (const [swatch, name] of this.swatches) swatch.style.borderTopColor = colour(p, name);
      this.cursor.style.background = p.text;
      this.cursor.style.top = `${a.top}px`;
      this.cursor.style.height = `${a.bottom - a.top}px`;
      this.canvas.setAttribute("aria-label", this.describe(run));
      this.setTime(player.timeOf(player.frame));
    }

    describe(run) {
      const spec = this.spec, player = this.player, parameter = player.data.parameter;
      const which = parameter ? `, for ${player.runText()}` : "";
      const series = spec.series.map((name, k) => {
        const v = run.series[k];
        return `${name} from ${short(v[0])} to ${short(v[v.length - 1])}, ` +
               `lowest ${short(Math.min(...v))}, highest ${short(Math.max(...v))}`;
      });
      const marks = spec.marks.map((m) => `${m.label} at ${short(m.value)}`);
      return `Plot of ${spec.label} against the simulated time, ${short(this.t0)} to ` +
             `${short(this.t1)} s${which}: ${series.join("; ")}` +
             (marks.length ? `. Marked: ${marks.join(", ")}.` : ".");
    }

    setTime(t) {
      const x = this.xOf(t);
      if (x === this.cursorX) return;
      this.cursorX = x;
      this.cursor.style.transform = `translateX(${(x - 1).toFixed(1)}px)`;
    }
  }

  // ---------------------------------------------------------- the player --
  class Player {
    constructor(root, data, runs) {
      this.root = root;
      this.data = data;
      this.frames = data.frames;
      this.poseCount = data.pose_count;
      this.runs = runs;
      this.run = data.parameter ? data.parameter.initial : 0;
      this.poses = this.runs[this.run].poses;
      this.frame = 0;
      this.playing = false;
      this.rendered = 0;          // frames drawn: the tests read the frame rate from it
      this.buildDom();
      this.buildScene();
      this.applyTheme();
      this.resize();
      this.setRun(this.run);
      new ResizeObserver(() => this.resize()).observe(this.view);
      const watch = new MutationObserver(() => this.applyTheme());
      watch.observe(document.documentElement, {attributes: true, attributeFilter: ["data-theme"]});
      if (document.body) watch.observe(document.body, {attributes: true, attributeFilter: ["data-jp-theme-light"]});
    }

    // ------------------------------------------------------------ the page --
    buildDom() {
      const root = this.root, data = this.data;
      const description = root.querySelector(".dq8-replay-description");
      this.view = element("div", {class: "dq8-replay-view"});
      root.insertBefore(this.view, root.firstChild);
      this.renderer = new T.WebGLRenderer({antialias: !isSoftwareWebGL(), preserveDrawingBuffer: true});
      this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
      const canvas = this.canvas = this.renderer.domElement;
      canvas.classList.add("dq8-replay-canvas");
      canvas.setAttribute("tabindex", "0");
      canvas.setAttribute("role", "img");
      canvas.setAttribute("aria-label", data.alt);
      canvas.setAttribute("aria-describedby", description.id);
      this.view.appendChild(canvas);
      this.labels = element("div", {class: "dq8-replay-labels", "aria-hidden": "true"}, this.view);
      if (data.title) element("div", {class: "dq8-replay-title", "aria-hidden": "true", text: data.title}, this.view);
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
      canvas.addEventListener("keydown", (event) => this.onKey(event));
      let last = controls;
      if (data.parameter) last = this.buildParameter(controls, description);
      if (data.plot) this.plot = new Plot(this, null);
      if (this.plot) last.after(this.plot.figure);
      // JupyterLab's shortcuts (arrow keys, Space) do not take the keys from
      // the view, the buttons and the sliders (Lumino skips a focused element
      // that carries this attribute).
      for (const node of root.querySelectorAll("canvas, button, input")) {
        node.setAttribute("data-lm-suppress-shortcuts", "true");
      }
    }

    // The run slider of a sweep: labelled with the parameter, its value shown
    // beside it and told to screen readers, the description's sentence kept up.
    buildParameter(after, description) {
      const parameter = this.data.parameter, id = `${description.id}-run`;
      const row = element("div", {class: "dq8-replay-parameter", role: "group",
                                  "aria-label": `Runs: ${spoken(parameter.name)}`});
      after.after(row);
      writeName(element("label", {for: id}, row), parameter.name);
      this.runSlider = element("input", {type: "range", id, min: "0", step: "1",
                                         max: String(parameter.values.length - 1),
                                         value: String(parameter.initial),
                                         class: "dq8-replay-run-slider"}, row);
      this.runSlider.addEventListener("input", () => this.setRun(Number(this.runSlider.value)));
      this.runValue = element("output", {for: id, class: "dq8-replay-run-value"}, row);
      this.runSentence = description.querySelector(".dq8-replay-run");
      return row;
    }

    runText() {
      const parameter = this.data.parameter, unit = parameter.unit ? " " + parameter.unit : "";
      return `${spoken(parameter.name)} = ${parameter.labels[this.run]}${unit}`;
    }

    setRun(index) {
      this.run = index;
      const run = this.runs[index];
      this.poses = run.poses;
      this.pathPositions.array.set(run.path);
      this.pathPositions.needsUpdate = true;
      const parameter = this.data.parameter;
      if (parameter) {
        this.runSlider.value = String(index);
        this.runSlider.setAttribute("aria-valuetext", this.runText());
        this.runValue.textContent = "";
        writeName(this.runValue, parameter.name);
        this.runValue.append(this.runText().slice(spoken(parameter.name).length));
        // The same sentence robots/replay.py writes for the first run.
        if (this.runSentence) this.runSentence.textContent =
          `Shown: ${this.runText()}.` + (run.description ? ` ${run.description}` : "");
      }
      if (this.plot) this.plot.draw();
      this.setFrame(this.frame);
      this.render();          // now: switching redraws at once, not on the next frame
    }

    timeOf(frame) {
      return this.data.t0 + frame * this.data.interval_ms / 1000;
    }

    // ----------------------------------------------------------- the scene --
    buildScene() {
      const data = this.data, sizes = data.sizes;
      this.scene = new T.Scene();
      this.scene.add(new T.HemisphereLight(0xffffff, 0x667788, 2.0));
      const sun = new T.DirectionalLight(0xffffff, 1.6);
      sun.position.set(1, -2, 4);
      this.scene.add(sun);
      this.themed = [];   // [material, palette name]

      // The robot: a link between consecutive frames, a cylinder on each joint
      // axis (the frame's z axis), red/green/blue axes on every frame. Few
      // draw calls, each instanced or merged: in software WebGL every call
      // costs (book/performance.md).
      const linkGeometry = new T.CylinderGeometry(1, 1, 1, 12);
      linkGeometry.rotateX(Math.PI / 2);   // along z, from z = -0.5 to 0.5
      const instanced = (geometry, colourName, count) => {
        const mesh = new T.InstancedMesh(geometry, this.themedMaterial(T.MeshLambertMaterial, colourName), count);
        mesh.frustumCulled = false;        // its instances move
        this.scene.add(mesh);
        return mesh;
      };
      const linkCount = this.poseCount - 1 - (data.tool ? 1 : 0);
      this.links = instanced(linkGeometry, "link", linkCount);
      this.tool = data.tool ? instanced(linkGeometry, "tool", 1) : null;
      const jointGeometry = new T.CylinderGeometry(sizes.joint_radius, sizes.joint_radius,
                                                   sizes.joint_height, 24);
      jointGeometry.rotateX(Math.PI / 2);
      this.joints = instanced(jointGeometry, "joint", data.joint_poses.length);
      // Every frame's three axes as one set of segments, coloured per vertex.
      const axes = new T.BufferGeometry();
      this.axisPositions = new T.Float32BufferAttribute(new Float32Array(this.poseCount * 18), 3);
      this.axisColours = new T.Float32BufferAttribute(new Float32Array(this.poseCount * 18), 3);
      axes.setAttribute("position", this.axisPositions);
      axes.setAttribute("color", this.axisColours);
      const axisLines = new T.LineSegments(axes, new T.LineBasicMaterial({vertexColors: true}));
      axisLines.frustumCulled = false;
      this.scene.add(axisLines);

      // The tip's path, at every stored sample (of the run shown).
      const path = new T.BufferGeometry();
      this.pathPositions = new T.Float32BufferAttribute(new Float32Array(this.runs[0].path.length), 3);
      path.setAttribute("position", this.pathPositions);
      const pathLine = new T.Line(path, this.themedMaterial(T.LineBasicMaterial, "path"));
      pathLine.frustumCulled = false;      // its points change with the run
      this.scene.add(pathLine);

      this.labelItems = [];
      for (const item of data.scene) {
        BUILDERS[item.kind](this, item);
        if (item.label) this.addLabel(item.label, item.label_at, item.color);
      }
      this.addGrid();
      this.setUpCamera();
    }

    themedMaterial(Kind, name, options) {
      const material = new Kind(options || {});
      this.themed.push([material, name]);
      return material;
    }

    addLabel(text, position, colourName) {
      const span = element("span", {text}, this.labels);
      this.labelItems.push({span, position: new T.Vector3(...position), colourName, shown: ""});
    }

    translucent(colourName, opacity) {
      return this.themedMaterial(T.MeshBasicMaterial, colourName,
        {transparent: true, opacity, side: T.DoubleSide, depthWrite: false});
    }

    outline(geometry, colourName) {
      return new T.LineSegments(new T.EdgesGeometry(geometry),
                                this.themedMaterial(T.LineBasicMaterial, colourName));
    }

    addSegment(start, end, colourName) {
      const geometry = new T.BufferGeometry();
      geometry.setAttribute("position", new T.Float32BufferAttribute([...start, ...end], 3));
      this.scene.add(new T.LineSegments(geometry, this.themedMaterial(T.LineBasicMaterial, colourName)));
    }

    addGrid() {
      // A square grid in the plane z = grid_z, one line every grid_step metres.
      const grid = this.data.grid, lines = [];
      for (let x = grid.min[0]; x <= grid.max[0] + 1e-9; x += grid.step) {
        lines.push(x, grid.min[1], grid.z, x, grid.max[1], grid.z);
      }
      for (let y = grid.min[1]; y <= grid.max[1] + 1e-9; y += grid.step) {
        lines.push(grid.min[0], y, grid.z, grid.max[0], y, grid.z);
      }
      const geometry = new T.BufferGeometry();
      geometry.setAttribute("position", new T.Float32BufferAttribute(lines, 3));
      this.scene.add(new T.LineSegments(geometry, this.themedMaterial(T.LineBasicMaterial, "grid")));
    }

    // The default view comes with the data (robots/replay.py, "view").
    setUpCamera() {
      const view = this.data.view;
      if (view.projection === "perspective") {
        this.camera = new T.PerspectiveCamera(view.fov, 4 / 3, view.near, view.far);
      } else {
        this.halfHeight = view.half_height;
        this.camera = new T.OrthographicCamera(-1, 1, 1, -1, view.near, view.far);
      }
      this.camera.up.set(0, 0, 1);
      this.home = {centre: new T.Vector3(...view.target), position: new T.Vector3(...view.position)};
      this.orbit = new T.OrbitControls(this.camera, this.canvas);
      this.orbit.addEventListener("change", () => this.requestRender());
      this.resetView();
    }

    resetView() {
      this.camera.position.copy(this.home.position);
      this.camera.zoom = 1;
      this.orbit.target.copy(this.home.centre);
      this.camera.lookAt(this.home.centre);
      this.camera.updateProjectionMatrix();
      this.orbit.update();
      this.requestRender();
    }

    applyTheme() {
      const dark = pageIsDark();
      this.palette = PALETTES[dark ? "dark" : "light"];
      const p = this.palette;
      this.renderer.setClearColor(new T.Color(p.background), 1);
      for (const [material, name] of this.themed) material.color = new T.Color(colour(p, name));
      const colours = p.axes.map((value) => new T.Color(value));
      for (let v = 0; v < this.poseCount * 6; v++) {
        const c = colours[Math.floor(v / 2) % 3];
        this.axisColours.array.set([c.r, c.g, c.b], 3 * v);
      }
      this.axisColours.needsUpdate = true;
      this.root.style.setProperty("--dq8-replay-border", dark ? "#484f58" : "#d0d7de");
      this.root.dataset.palette = dark ? "dark" : "light";
      for (const item of this.labelItems) item.span.style.color = colour(p, item.colourName);
      const title = this.root.querySelector(".dq8-replay-title");
      if (title) title.style.color = p.text;
      if (this.plot && this.pathPositions) this.plot.draw();
      this.requestRender();
    }

    // ------------------------------------------------------------ a frame --
    setFrame(frame) {
      this.frame = frame;
      const base = frame * this.poseCount * 7, P = this.poses;
      const position = (i) => new T.Vector3(P[base + 7 * i], P[base + 7 * i + 1], P[base + 7 * i + 2]);
      const rotation = (i) => new T.Quaternion(P[base + 7 * i + 4], P[base + 7 * i + 5],
                                               P[base + 7 * i + 6], P[base + 7 * i + 3]).normalize();
      const matrix = new T.Matrix4(), one = new T.Vector3(1, 1, 1), L = this.data.sizes.frame_length;
      this.data.joint_poses.forEach((pose, k) => {
        this.joints.setMatrixAt(k, matrix.compose(position(pose), rotation(pose), one));
      });
      const z = new T.Vector3(0, 0, 1), none = new T.Vector3(0, 0, 0);
      for (let i = 0; i + 1 < this.poseCount; i++) {
        const isTool = this.tool && i + 2 === this.poseCount;
        const a = position(i), b = position(i + 1), along = b.clone().sub(a), length = along.length();
        const radius = isTool ? this.data.sizes.tool_radius : this.data.sizes.link_radius;
        if (length > 1e-9) {
          matrix.compose(a.add(b).multiplyScalar(0.5),
                         new T.Quaternion().setFromUnitVectors(z, along.divideScalar(length)),
                         new T.Vector3(radius, radius, length));
        } else {
          matrix.compose(a, new T.Quaternion(), none);     // two poses at one place: no link
        }
        (isTool ? this.tool : this.links).setMatrixAt(isTool ? 0 : i, matrix);
      }
      const axes = this.axisPositions.array;
      for (let i = 0; i < this.poseCount; i++) {
        const origin = position(i), turn = rotation(i);
        for (let k = 0; k < 3; k++) {
          const tip = new T.Vector3(k === 0 ? L : 0, k === 1 ? L : 0, k === 2 ? L : 0)
            .applyQuaternion(turn).add(origin);
          axes.set([origin.x, origin.y, origin.z, tip.x, tip.y, tip.z], 18 * i + 6 * k);
        }
      }
      for (const mesh of [this.joints, this.links, this.tool]) if (mesh) mesh.instanceMatrix.needsUpdate = true;
      this.axisPositions.needsUpdate = true;
      this.slider.value = String(frame);
      const time = `t = ${this.timeOf(frame).toFixed(2)} s`;
      this.clock.textContent = time;
      this.slider.setAttribute("aria-valuetext", time);
      if (this.plot) this.plot.setTime(this.timeOf(frame));
      this.requestRender();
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

    // ----------------------------------------------------------- keyboard --
    onKey(event) {
      const step = Math.PI / 24, offset = this.camera.position.clone().sub(this.orbit.target);
      const turn = (axis, angle) => {
        offset.applyAxisAngle(axis, angle);
        this.camera.position.copy(this.orbit.target).add(offset);
      };
      const right = new T.Vector3().crossVectors(offset, this.camera.up).normalize();
      const pan = (dx, dy) => {
        const scale = this.camera.isOrthographicCamera
          ? this.halfHeight / this.camera.zoom : offset.length() * 0.4;
        const up = new T.Vector3().crossVectors(right, offset).normalize();
        const move = right.multiplyScalar(dx * 0.1 * scale).add(up.multiplyScalar(dy * 0.1 * scale));
        this.camera.position.add(move);
        this.orbit.target.add(move);
      };
      const zoom = (factor) => {
        if (this.camera.isOrthographicCamera) this.camera.zoom *= factor;
        else this.camera.position.copy(this.orbit.target).addScaledVector(offset, 1 / factor);
        this.camera.updateProjectionMatrix();
      };
      const key = event.key;
      if (event.shiftKey && key.startsWith("Arrow")) {
        pan({ArrowLeft: -1, ArrowRight: 1}[key] || 0, {ArrowUp: 1, ArrowDown: -1}[key] || 0);
      } else if (key === "ArrowLeft") turn(this.camera.up, -step);
      else if (key === "ArrowRight") turn(this.camera.up, step);
      else if (key === "ArrowUp" || key === "ArrowDown") {
        const angle = key === "ArrowUp" ? step : -step;
        const polar = offset.angleTo(this.camera.up);
        if (polar - angle > 1e-3 && polar - angle < Math.PI - 1e-3) turn(right, -angle);
      } else if (key === "+" || key === "=") zoom(1.2);
      else if (key === "-" || key === "_") zoom(1 / 1.2);
      else if (key === "0" || key === "Home") { this.resetView(); event.preventDefault(); return; }
      else if (key === " " || key === "k") { this.playing ? this.pause() : this.play(); }
      else if (key === "." || key === ",") { this.pause(); this.setFrame(Math.min(this.frames - 1, Math.max(0, this.frame + (key === "." ? 1 : -1)))); }
      else return;
      event.preventDefault();
      this.orbit.update();
      this.requestRender();
    }

    // ---------------------------------------------------------- rendering --
    resize() {
      const width = Math.max(1, this.view.clientWidth), height = Math.max(1, this.view.clientHeight);
      this.viewSize = [width, height];       // read here only, not at every frame
      this.renderer.setSize(width, height, false);
      const aspect = width / height;
      if (this.camera.isOrthographicCamera) {
        const h = this.halfHeight;
        Object.assign(this.camera, {left: -h * aspect, right: h * aspect, top: h, bottom: -h});
      } else {
        this.camera.aspect = aspect;
      }
      this.camera.updateProjectionMatrix();
      if (this.plot) this.plot.draw();
      this.requestRender();
    }

    requestRender() {
      this.dirty = true;
      if (this.renderQueued) return;
      this.renderQueued = true;
      requestAnimationFrame(() => { this.renderQueued = false; if (this.dirty) this.render(); });
    }

    render() {
      this.dirty = false;
      this.renderer.render(this.scene, this.camera);
      this.rendered += 1;
      const [width, height] = this.viewSize;
      for (const item of this.labelItems) {
        const p = item.position.clone().project(this.camera);
        const visible = Math.abs(p.x) <= 1 && Math.abs(p.y) <= 1 && p.z <= 1;
        // Written only when it moved: a style change costs the whole page a
        // layout and a paint (book/performance.md).
        const shown = visible ? `${((p.x + 1) / 2 * width).toFixed(1)},${((1 - p.y) / 2 * height).toFixed(1)}` : "";
        if (shown === item.shown) continue;
        item.shown = shown;
        item.span.style.display = visible ? "" : "none";
        if (!visible) continue;
        const [left, top] = shown.split(",");
        item.span.style.left = `${left}px`;
        item.span.style.top = `${top}px`;
      }
    }
  }

  window.DQ8Replay = {
    players: [],      // in the order of the page, once each has started
    async mount(root) {
      if (!document.getElementById("dq8-replay-style")) {
        element("style", {id: "dq8-replay-style", text: STYLE}, document.head);
      }
      if (typeof DecompressionStream === "undefined") {
        const message = element("p", {class: "dq8-replay-error", text: "This browser cannot unpack "
          + "the replay (it lacks DecompressionStream: Chrome 80, Firefox 113, Safari 16.4 and later "
          + "have it). The text below describes the motion."});
        root.insertBefore(message, root.querySelector(".dq8-replay-description"));
        return null;
      }
      if (!hasWebGL()) {
        // The book puts a strip of keyframes in the replay (book/_ext/keyframes.py);
        // its stylesheet shows it for this class.
        root.classList.add("dq8-no-webgl");
        const message = element("p", {class: "dq8-replay-error", text: "This browser has no "
          + "WebGL, so the replay cannot play here. "
          + (root.querySelector(".dq8-keyframes") ? "Its keyframes show the motion; " : "")
          + "the text below describes it."});
        root.insertBefore(message, root.querySelector(".dq8-replay-description"));
        return null;
      }
      const data = JSON.parse(root.querySelector("script.dq8-replay-data").textContent);
      const runs = await Promise.all(data.runs.map((run) => decodeRun(run, data)));
      const player = new Player(root, data, runs);
      root.dq8Player = player;
      this.players = [...document.querySelectorAll("div.dq8-replay")]
        .map((div) => div.dq8Player).filter(Boolean);
      return player;
    },
  };
})();
