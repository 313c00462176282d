/* The replay player's plot: a run's time series under the 3D view, with a
 * cursor at the time shown (one part of the player: see replay.js).
 */
const PLOT_HEIGHT = 150;                                     // CSS pixels
const PLOT_MARGIN = {left: 56, right: 12, top: 10, bottom: 26};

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

// What a sweep's runs do beyond its first mark (a limit, a wall) is often a
// small fraction of the range the plot shows (the lesson's overshoots: 0.0076
// rad of 0.42, 0.11 m of 4.4, 2 to 4 pixels): the zoom shows the band around
// the line where they cross it. The runs cross to one side of the line and
// stay mostly on the other, so the band is twice the farthest any run goes
// to its lesser side, on either side of the line; null if no run crosses it.
function zoomBand(spec, runs) {
  if (!spec.marks.length) return null;
  const line = spec.marks[0].value;
  let above = 0, below = 0;
  for (const run of runs) {
    for (const values of run.series) {
      for (const v of values) {
        above = Math.max(above, v - line);
        below = Math.max(below, line - v);
      }
    }
  }
  const beyond = Math.min(above, below);
  const [low, high] = spec.range;
  if (!(beyond > 1e-6 * (high - low))) return null;     // round-off is not a crossing
  return [line - 2 * beyond, line + 2 * beyond];
}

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
    this.band = zoomBand(spec, player.runs);
    if (this.band) {
      this.zoom = element("button", {type: "button", class: "dq8-replay-zoom", "aria-pressed": "false",
                                     text: "Zoom to the dashed line"}, this.figure);
      this.zoom.addEventListener("click", () => this.setZoomed(!this.zoomed));
    }
    this.zoomed = false;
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

  // The y range shown: the plot's own, or, zoomed, the band around the
  // dashed line where the runs cross it.
  range() {
    return this.zoomed ? this.band : this.spec.range;
  }

  setZoomed(zoomed) {
    this.zoomed = zoomed;
    this.zoom.setAttribute("aria-pressed", String(zoomed));
    this.draw();
  }

  yOf(value) {
    const a = this.area(), [low, high] = this.range();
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
    const [low, high] = this.range();
    for (const v of ticks(low, high, 4)) {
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
    const which = parameter ? `, for ${player.sweep.text()}` : "";
    const series = spec.series.map((name, k) => {
      const v = run.series[k];
      return `${name} from ${short(v[0])} to ${short(v[v.length - 1])}, ` +
             `lowest ${short(Math.min(...v))}, highest ${short(Math.max(...v))}`;
    });
    const marks = spec.marks.map((m) => `${m.label} at ${short(m.value)}`);
    return `Plot of ${spec.label} against the simulated time, ${short(this.t0)} to ` +
           `${short(this.t1)} s${which}: ${series.join("; ")}` +
           (marks.length ? `. Marked: ${marks.join(", ")}.` : ".") +
           (this.zoomed ? ` Zoomed in: ${short(this.band[0])} to ${short(this.band[1])} shown.` : "");
  }

  setTime(t) {
    const x = this.xOf(t);
    if (x === this.cursorX) return;
    this.cursorX = x;
    this.cursor.style.transform = `translateX(${(x - 1).toFixed(1)}px)`;
  }
}
