/* The replay player's input: what the wheel, a touch and a key do (one part of
 * the player: see replay.js). Every rule of the page's scroll and of the
 * keyboard is here:
 *
 * - The wheel scrolls the page. It zooms the view only with Ctrl (⌘ on a
 *   Mac) held, or once the reader has clicked into the view (while the view
 *   has the focus); a wheel that scrolls the page past a view shows a hint
 *   that says so, as map embeds do. A trackpad's pinch comes as Ctrl+wheel.
 * - On a touch screen one finger scrolls the page (the browser's own scroll);
 *   two fingers turn the view (moving together) and zoom it (pinching).
 * - The mouse turns the view with a drag and pans it with a right-drag
 *   (three.js's OrbitControls).
 * - The focused view takes its own keys (below) and nothing else; a button
 *   or a slider takes only the keys it uses itself, unmodified. Every other
 *   key, and every key with Ctrl, ⌘ or Alt, goes on to the page: JupyterLab's shortcuts
 *   (Ctrl+S, Escape, Shift+Enter) work while a replay has the focus.
 */
const MAC = /Mac|iPhone|iPad/.test(navigator.platform || navigator.userAgent || "");
const HINT_MS = 1500;
const TURN_STEP = Math.PI / 24;            // a key's turn
const ZOOM_STEP = 1.2;                     // a key's zoom
// The keys a control uses itself (with no Ctrl, ⌘, Alt or Shift: Shift+Enter
// is JupyterLab's); the view's are in onKey.
const CONTROL_KEYS = {
  range: ["ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown", "Home", "End", "PageUp", "PageDown"],
  button: [" ", "Enter"],
};
const withCommandKey = (event) => event.ctrlKey || event.metaKey || event.altKey;

class Input {
  constructor(player) {
    this.player = player;
    const scene = this.scene = player.scene, canvas = scene.canvas, area = this.area = scene.canvas.parentElement;
    this.orbit = new T.OrbitControls(scene.camera, canvas);
    this.orbit.enableZoom = false;          // onWheel turns it on for the wheels that zoom
    this.orbit.addEventListener("change", () => player.requestRender());
    // OrbitControls takes every touch (touch-action: none); one finger is the page's.
    canvas.style.touchAction = "pan-x pan-y";
    this.hint = element("div", {class: "dq8-replay-hint", "aria-hidden": "true",
                                text: `${MAC ? "⌘" : "Ctrl"} + scroll to zoom, or click the view first`},
                        area);
    // On the view, in the capture phase: before OrbitControls sees the event.
    area.addEventListener("wheel", (event) => this.onWheel(event), {capture: true, passive: true});
    for (const type of ["pointerdown", "pointermove", "pointerup", "pointercancel"]) {
      area.addEventListener(type, (event) => this.onPointer(event), {capture: true});
    }
    for (const type of ["touchstart", "touchmove", "touchend", "touchcancel"]) {
      area.addEventListener(type, (event) => this.onTouch(event), {passive: false});
    }
    canvas.addEventListener("keydown", (event) => this.onKey(event));
    for (const node of player.root.querySelectorAll("button, input[type=range]")) {
      const keys = CONTROL_KEYS[node.type === "range" ? "range" : "button"];
      node.addEventListener("keydown", (event) => {
        if (!withCommandKey(event) && !event.shiftKey && keys.includes(event.key)) event.stopPropagation();
      });
    }
    this.resetView();
  }

  // -------------------------------------------------------------- wheel --
  onWheel(event) {
    const zooms = event.ctrlKey || event.metaKey || document.activeElement === this.scene.canvas;
    this.orbit.enableZoom = zooms;           // off: OrbitControls leaves the wheel to the page
    if (!zooms) this.showHint();
  }

  showHint() {
    this.hint.classList.add("dq8-shown");
    clearTimeout(this.hintTimer);
    this.hintTimer = setTimeout(() => this.hint.classList.remove("dq8-shown"), HINT_MS);
  }

  // ------------------------------------------------------ mouse, touch --
  onPointer(event) {
    if (event.pointerType === "touch") {
      event.stopPropagation();               // touches are onTouch's, not OrbitControls'
    } else if (event.type === "pointerdown") {
      this.scene.canvas.focus({preventScroll: true});   // a click into the view: the wheel zooms
    }
  }

  onTouch(event) {
    if (event.touches.length < 2) {          // one finger (or none): the page scrolls
      this.pinch = null;
      return;
    }
    event.preventDefault();                  // two: the view's, not the page's scroll or zoom
    const [a, b] = event.touches;
    const now = {x: (a.clientX + b.clientX) / 2, y: (a.clientY + b.clientY) / 2,
                 spread: Math.hypot(a.clientX - b.clientX, a.clientY - b.clientY)};
    if (this.pinch && event.type === "touchmove") {
      const size = Math.max(1, this.area.clientHeight);
      this.turn(-Math.PI * (now.x - this.pinch.x) / size);
      this.tilt(Math.PI * (now.y - this.pinch.y) / size);
      if (this.pinch.spread > 0 && now.spread > 0) this.zoom(now.spread / this.pinch.spread);
      this.moved();
    }
    this.pinch = now;
  }

  // ------------------------------------------------------------- keys --
  onKey(event) {
    if (withCommandKey(event)) return;       // the page's (Ctrl+S, ...)
    const key = event.key;
    if (event.shiftKey && key.startsWith("Arrow")) {
      this.pan({ArrowLeft: -1, ArrowRight: 1}[key] || 0, {ArrowUp: 1, ArrowDown: -1}[key] || 0);
    } else if (key === "ArrowLeft") this.turn(-TURN_STEP);
    else if (key === "ArrowRight") this.turn(TURN_STEP);
    else if (key === "ArrowUp") this.tilt(TURN_STEP);
    else if (key === "ArrowDown") this.tilt(-TURN_STEP);
    else if (key === "+" || key === "=") this.zoom(ZOOM_STEP);
    else if (key === "-" || key === "_") this.zoom(1 / ZOOM_STEP);
    else if (key === "0" || key === "Home") this.resetView();
    else if (key === " " || key === "k") this.player.playing ? this.player.pause() : this.player.play();
    else if (key === "." || key === ",") this.player.step(key === "." ? 1 : -1);
    else return;                             // not the view's: the page's
    event.preventDefault();
    event.stopPropagation();
    this.moved();
  }

  // ------------------------------------------------ moving the camera --
  offset() {
    return this.scene.camera.position.clone().sub(this.orbit.target);
  }

  // About the vertical axis through the centre.
  turn(angle) {
    const offset = this.offset().applyAxisAngle(this.scene.camera.up, angle);
    this.scene.camera.position.copy(this.orbit.target).add(offset);
  }

  // Towards or away from the vertical, never past it.
  tilt(angle) {
    const camera = this.scene.camera, offset = this.offset();
    const polar = offset.angleTo(camera.up);
    if (!(polar - angle > 1e-3 && polar - angle < Math.PI - 1e-3)) return;
    const right = new T.Vector3().crossVectors(offset, camera.up).normalize();
    camera.position.copy(this.orbit.target).add(offset.applyAxisAngle(right, -angle));
  }

  pan(dx, dy) {
    const camera = this.scene.camera, offset = this.offset();
    const scale = camera.isOrthographicCamera ? this.scene.halfHeight / camera.zoom : offset.length() * 0.4;
    const right = new T.Vector3().crossVectors(offset, camera.up).normalize();
    const up = new T.Vector3().crossVectors(right, offset).normalize();
    const move = right.multiplyScalar(dx * 0.1 * scale).add(up.multiplyScalar(dy * 0.1 * scale));
    camera.position.add(move);
    this.orbit.target.add(move);
  }

  zoom(factor) {
    const camera = this.scene.camera;
    if (camera.isOrthographicCamera) camera.zoom *= factor;
    else {
      const offset = this.offset();       // before the camera moves
      camera.position.copy(this.orbit.target).addScaledVector(offset, 1 / factor);
    }
    camera.updateProjectionMatrix();
  }

  moved() {
    this.orbit.update();
    this.player.requestRender();
  }

  resetView() {
    const camera = this.scene.camera, home = this.scene.home;
    camera.position.copy(home.position);
    camera.zoom = 1;
    this.orbit.target.copy(home.centre);
    camera.lookAt(home.centre);
    camera.updateProjectionMatrix();
    this.moved();
  }
}
