"""The 3D replays of the built book, used in Chromium as a reader uses them.

Every ``div.dq8-replay`` (what ``robots.replay.replay_robot`` and
``replay_sweep`` write) of every page is checked: its WebGL canvas is drawn;
Play advances the simulated time in real time and Pause stops it; a drag and
the keyboard turn the view; the slider and the buttons work from the
keyboard; it has a text alternative; it embeds only its own data (at most
150 kB, a sweep 300 kB) while the player is loaded once from ``_static``;
nothing is asked of the network and nothing is logged as an error. A
screenshot of each replay is saved in light and in dark mode, and the dark
one must be dark, plot included.

Every sweep (a replay with a parameter slider): moving the slider from the
keyboard changes the drawn scene and the plot and keeps the time; a switch
redraws at once, in its input event (how long that takes is `make bench`'s,
against its 50 ms budget); the slider is reachable with Tab and labelled, and the
text description names the parameter and its values. Every plot's cursor
follows Play, and Play never shows a frame before the one it started from.
The lesson has its three sweeps, and each overshoot its prose points to in a
plot is drawn at least 10 px beyond the dashed line once the reader zooms to
it (PROSE_FEATURES). The JupyterLab test plays a replay and
switches a sweep there, from the keyboard, offline, after its kernel is shut
down. A browser without DecompressionStream says so.

Headless Chromium draws WebGL with SwiftShader (on the CPU). Run
``make book`` first; ``make test`` does both.

No test here measures a time (issue 27): the tests that play a replay drive
the player with a clock of their own (MANUAL_CLOCK), so that "real time"
means "the frame due by the clock" whatever the machine's load, and every
wait is for a condition (the next animation frames, a palette applied).
"""
import json
import re

import pytest
from book_pages import (HARMLESS_CONSOLE_ERRORS, HARMLESS_PAGE_ERRORS, LAPTOP, PAGES,
                        JupyterServer, harmless, reach)
from conftest import HTML, SCREENSHOTS

from robots.replay import MAX_DATA_BYTES, MAX_SWEEP_BYTES



def _has_replays(file):
    """Whether the built page holds a replay; a page not built (yet, or not
    since it was added to _toc.yml) is kept, so that its tests say so instead
    of the collection failing for every test of the project."""
    page = HTML / f"{file}.html"
    return not page.is_file() or 'class="dq8-replay"' in page.read_text(errors="replace")


REPLAY_PAGES = [file for file in PAGES if _has_replays(file)]
# The steps of the manual clock while a replay plays, in intervals: on time,
# then a late animation frame (the frame due by then is shown, not the next
# one), then early ones (no frame before it is due).
PLAY_STEPS = (0.5, 1, 1, 1, 3, 1, 0.25, 0.25, 1, 1)
LIBRARY = "_static/dq8-replay.js"
LESSON_SWEEPS = {"τη_JL", "λ²", "η_d"}


def _sweep_count(file):
    html = (HTML / f"{file}.html").read_text(errors="replace")
    return sum(int(runs) > 1 for runs in re.findall(r'class="dq8-replay"[^>]*data-runs="(\d+)"', html))


SWEEP_PAGES = [file for file in REPLAY_PAGES if _sweep_count(file)] \
    if (HTML / "index.html").is_file() else PAGES

# Pixels of the canvas: how many differ from its background, and a checksum.
_PIXELS_JS = """
(div) => {
  const canvas = div.querySelector('canvas.dq8-replay-canvas');
  const copy = document.createElement('canvas');
  copy.width = canvas.width; copy.height = canvas.height;
  const context = copy.getContext('2d');
  context.drawImage(canvas, 0, 0);
  const pixels = context.getImageData(0, 0, copy.width, copy.height).data;
  const [r0, g0, b0] = pixels.slice(0, 3);   // a corner: the background
  let drawn = 0, sum = 0;
  for (let i = 0; i < pixels.length; i += 4) {
    const d = Math.abs(pixels[i] - r0) + Math.abs(pixels[i + 1] - g0) + Math.abs(pixels[i + 2] - b0);
    if (d > 30) drawn++;
    sum = (sum * 31 + pixels[i] + 7 * pixels[i + 1] + 13 * pixels[i + 2]) % 1000000007;
  }
  return {drawn: drawn / (pixels.length / 4), checksum: sum, background: [r0, g0, b0],
          webgl2: div.dq8Player.renderer.capabilities.isWebGL2};
}
"""

_STATE_JS = """
(div) => {
  const p = div.dq8Player;
  const run = div.querySelector('.dq8-replay-run-slider'), sentence = div.querySelector('.dq8-replay-run');
  return {frame: p.frame, playing: p.playing, rendered: p.rendered, run: p.run,
          clock: div.querySelector('output.dq8-replay-time').textContent,
          slider: Number(div.querySelector('input.dq8-replay-slider').value),
          now: performance.now(), camera: p.camera.position.toArray().map(x => +x.toFixed(6)),
          zoom: p.camera.zoom, palette: div.dataset.palette,
          runSlider: run && Number(run.value), runValueText: run && run.getAttribute('aria-valuetext'),
          runShown: run && div.querySelector('output.dq8-replay-run-value').textContent,
          sentence: sentence && sentence.textContent,
          cursorX: p.plot ? p.plot.cursorX : null};
}
"""


def _replays(tab):
    return tab.page.locator("div.dq8-replay")


def _state(tab, k):
    return tab.page.evaluate(_STATE_JS, _replays(tab).nth(k).element_handle())


def _pixels(tab, k):
    # A requested frame is drawn on the next animation frame: wait for the
    # one after it, not for a time.
    tab.page.evaluate("() => new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done)))")
    return tab.page.evaluate(_PIXELS_JS, _replays(tab).nth(k).element_handle())


def _clock_seconds(state):
    match = re.fullmatch(r"t = (-?[\d.]+) s", state["clock"])
    assert match, f"the time display reads {state['clock']!r}, not 't = ... s'"
    return float(match[1])


def _where(file, k=None):
    return f"page {file}" + ("" if k is None else f", replay {k + 1}")


def test_the_book_has_replays():
    assert (HTML / "index.html").is_file(), "build the book first: make book"
    assert len(REPLAY_PAGES) >= 2, f"replays expected on the lesson and the homework: {REPLAY_PAGES}"


@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_replays_embed_only_their_data_and_load_the_player_once(tabs, file):
    tab = tabs(file)
    built = (HTML / f"{file}.html").read_text(errors="replace")
    # The inline copy of the player a cell output carries is replaced by one
    # reference to the copy in _static, the same file for every page.
    assert built.count('class="dq8-replay-library"') == 1, \
        f"{_where(file)}: the player should be referenced once"
    assert re.search(r'<script class="dq8-replay-library" src="(\.\./)*' + re.escape(LIBRARY) + '">', built)
    assert "DQ8_THREE" not in built, f"{_where(file)}: three.js is inlined in the page"
    loads = [url for url in tab.requests if url.endswith(LIBRARY)]
    assert len(loads) == 1, f"{_where(file)}: the player was requested {len(loads)} times"
    sizes = tab.page.evaluate("() => [...document.querySelectorAll('script.dq8-replay-data')]"
                              ".map(s => new Blob([s.textContent]).size)")
    assert sizes and len(sizes) == _replays(tab).count()
    runs = [int(div.get_attribute("data-runs")) for div in _replays(tab).all()]
    heavy = [(size, count) for size, count in zip(sizes, runs)
             if size > (MAX_SWEEP_BYTES if count > 1 else MAX_DATA_BYTES)]
    assert not heavy, (f"{_where(file)}: replay data over {MAX_DATA_BYTES / 1000:g} kB "
                       f"(a sweep {MAX_SWEEP_BYTES / 1000:g} kB): (bytes, runs) {heavy}")
    # The page's own weight, replays included, is test_book_pages.test_page_stays_light's.


@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_each_replay_is_drawn_and_has_a_text_alternative(tabs, file):
    tab = tabs(file)
    problems = list(tab.ready_problems)
    for k in range(_replays(tab).count()):
        div = _replays(tab).nth(k)
        reach(div)
        pixels = _pixels(tab, k)
        if not pixels["webgl2"]:
            problems.append(f"{_where(file, k)}: no WebGL 2 context")
        if pixels["drawn"] < 0.01:
            problems.append(f"{_where(file, k)}: the canvas is blank "
                            f"({pixels['drawn']:.2%} of its pixels drawn)")
        canvas = div.locator("canvas.dq8-replay-canvas")
        label = canvas.get_attribute("aria-label") or ""
        described = tab.page.evaluate(
            "(c) => (document.getElementById(c.getAttribute('aria-describedby')) || {}).textContent || ''",
            canvas.element_handle())
        if canvas.get_attribute("role") != "img" or "3D replay of a" not in label:
            problems.append(f"{_where(file, k)}: the view has no text alternative ({label!r})")
        if label not in described or "frames" not in described:
            problems.append(f"{_where(file, k)}: the description under the view does not "
                            f"repeat the text alternative: {described!r}")
    assert not problems, "\n".join(problems)


# The page's clock and animation frames, replaced for the length of one
# evaluate() by a clock the test moves: `clock.now` is what performance.now()
# returns, `clock.frame()` runs the animation-frame callbacks queued so far
# (with a time `clock.lag` ms behind the clock, as a late frame's is).
MANUAL_CLOCK = """
  const clock = {now: performance.now(), lag: 0, queue: []};
  const realFrame = window.requestAnimationFrame;
  performance.now = () => clock.now;
  window.requestAnimationFrame = (callback) => clock.queue.push(callback);
  clock.frame = () => {
    const due = clock.queue;
    clock.queue = [];
    due.forEach(callback => callback(clock.now - clock.lag));
  };
  // One step of the clock: the player's step, then the render it asked for.
  clock.step = (ms) => { clock.now += ms; clock.frame(); clock.frame(); };
  clock.restore = () => {
    delete performance.now;
    window.requestAnimationFrame = realFrame;
    clock.queue.forEach(callback => realFrame(callback));
  };
"""

# Play from the first frame with the Play button, moving the manual clock by
# PLAY_STEPS; after each step, what the time display, the slider and the
# player show. Then Pause with the same button and move the clock on: nothing
# may move.
_PLAY_JS = """
async ([div, steps]) => {
  const player = div.dq8Player, shown = div.querySelector('output.dq8-replay-time');
  const button = div.querySelector('button.dq8-replay-play');
  const slider = div.querySelector('input.dq8-replay-slider');
""" + MANUAL_CLOCK + """
  try {
    player.pause();
    slider.value = '0';
    slider.dispatchEvent(new Event('input'));
    clock.frame();
    const rendered = player.rendered, started = clock.now;
    button.click();
    const playing = player.playing, label = button.textContent;
    const records = [];
    for (const ms of steps) {
      clock.step(ms);
      records.push([clock.now - started, shown.textContent, Number(slider.value), player.frame]);
    }
    button.click();
    const paused = {playing: player.playing, frame: player.frame, label: button.textContent};
    const drawn = player.rendered - rendered;
    clock.step(20 * player.data.interval_ms);
    return {records, playing, label, paused, drawn, later: player.frame};
  } finally {
    clock.restore();
  }
}
"""


def _check_playback(tab, file, k):
    """Play on the manual clock: each step shows the frame due by the clock,
    in the slider and the time display, and draws it; Pause stops it. Then
    Play on the page's own clock, until the frame has moved on."""
    problems = []
    div = _replays(tab).nth(k)
    reach(div)
    interval = float(div.get_attribute("data-interval-ms"))
    frames = int(div.get_attribute("data-frames"))
    duration = float(div.get_attribute("data-duration-s"))
    if abs((frames - 1) * interval / 1000 - duration) > 1e-3:
        problems.append(f"{frames} frames {interval:g} ms apart do not last {duration:g} s")
    steps = [step * interval for step in PLAY_STEPS]
    run = tab.page.evaluate(_PLAY_JS, [div.element_handle(), steps])
    if not run["playing"] or run["label"] != "Pause":
        problems.append(f"the Play button did not start it (its label reads {run['label']!r})")
    if run["paused"]["playing"] or run["paused"]["label"] != "Play":
        problems.append("the Pause button did not stop it")
    if run["later"] != run["paused"]["frame"]:
        problems.append(f"Pause did not stop it: frame {run['paused']['frame']} became {run['later']}")
    first = _clock_seconds({"clock": run["records"][0][1]}) - run["records"][0][3] * interval / 1000
    changes, previous = 0, 0
    for elapsed, clock, slider, frame in run["records"]:
        due = min(frames - 1, int(elapsed // interval))
        if frame != due:
            problems.append(f"not real time: {elapsed:g} ms after Play it shows frame {frame}, "
                            f"not frame {due}, the one due")
            break
        shown = _clock_seconds({"clock": clock}) - first
        if slider != frame or abs(shown - frame * interval / 1000) > 1e-6:
            problems.append(f"frame {frame}: the slider reads {slider} and the time {clock}")
            break
        changes, previous = changes + (frame != previous), frame
    if run["drawn"] < changes:
        problems.append(f"{changes} frames shown but {run['drawn']} drawn")
    # The page's own clock and animation frames: Play moves the frame on. A
    # condition, not a time; the timeout only stops a hang.
    handle = div.element_handle()
    tab.page.evaluate("(div) => { div.dq8Player.setFrame(0); div.dq8Player.play(); }", handle)
    try:
        tab.page.wait_for_function("(div) => div.dq8Player.frame >= 3", arg=handle, timeout=60_000)
    except Exception:  # noqa: BLE001 - reported with the others
        problems.append("on the page's own clock, Play did not move past frame 2 in 60 s")
    finally:
        tab.page.evaluate("(div) => div.dq8Player.pause()", handle)
    return [f"{_where(file, k)}: {p}" for p in problems], run["drawn"]


@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_play_advances_the_simulated_time_in_real_time(tabs, file):
    tab = tabs(file)
    mark = tab.mark()
    problems = []
    for k in range(_replays(tab).count()):
        found, _ = _check_playback(tab, file, k)
        problems += found
    console, errors = tab.new_errors_since(mark)
    problems += [f"JavaScript error while playing: {e}" for e in errors
                 if not harmless(e, HARMLESS_PAGE_ERRORS)]
    problems += [f"console error while playing: {e}" for e in console
                 if not harmless(e, HARMLESS_CONSOLE_ERRORS)]
    assert not problems, "\n".join(problems)


# Animation frames whose time precedes the call to play(), as a late frame's
# does on a loaded machine: Play from frame 5 must never show frame 4.
_EARLY_FRAMES_JS = """
async (div) => {
  const player = div.dq8Player, shown = [];
""" + MANUAL_CLOCK + """
  try {
    clock.lag = 30;
    player.pause();
    player.setFrame(5);
    player.play();
    for (let i = 0; i < 8; i++) {
      clock.step(player.data.interval_ms / 2);
      shown.push(player.frame);
    }
    player.pause();
  } finally {
    clock.restore();
  }
  return shown;
}
"""


@pytest.mark.parametrize("file", REPLAY_PAGES[:1])
def test_play_never_shows_a_frame_before_the_one_it_started_from(tabs, file):
    tab = tabs(file)
    div = _replays(tab).first
    reach(div)
    shown = tab.page.evaluate(_EARLY_FRAMES_JS, div.element_handle())
    assert shown and min(shown) >= 5, f"Play from frame 5 showed frames {shown[:8]}"


@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_a_drag_and_the_keyboard_turn_the_view(tabs, file):
    tab = tabs(file)
    page = tab.page
    problems = []
    for k in range(_replays(tab).count()):
        div = _replays(tab).nth(k)
        canvas = div.locator("canvas.dq8-replay-canvas")
        reach(div)
        div.locator("button.dq8-replay-reset").click()
        home = _pixels(tab, k)
        box = canvas.bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + 120, y + 40, steps=6)
        page.mouse.up()
        dragged = _pixels(tab, k)
        if dragged["checksum"] == home["checksum"]:
            problems.append(f"{_where(file, k)}: a drag did not change the view")
        # The keyboard: the view takes the focus and turns, zooms, resets.
        canvas.focus()
        canvas.press("0")
        if _pixels(tab, k)["checksum"] != home["checksum"]:
            problems.append(f"{_where(file, k)}: key 0 does not bring back the first view")
        for key, what in (("ArrowRight", "turn"), ("ArrowDown", "tilt"), ("+", "zoom in"),
                          ("Shift+ArrowLeft", "pan")):
            shown = _pixels(tab, k)["checksum"]
            canvas.press(key)
            if _pixels(tab, k)["checksum"] == shown:
                problems.append(f"{_where(file, k)}: key {key} did not {what} the view")
        canvas.press("0")
        # Tab moves from the view to Play; Enter plays, Space pauses.
        page.keyboard.press("Tab")
        focused = page.evaluate("() => document.activeElement.className")
        if focused != "dq8-replay-play":
            problems.append(f"{_where(file, k)}: Tab from the view goes to {focused!r}, not Play")
        handle = div.element_handle()
        page.keyboard.press("Enter")
        for key, playing in (("Enter", "true"), (" ", "false")):
            if key == " ":
                page.keyboard.press(" ")
            try:
                page.wait_for_function(f"(div) => div.dq8Player.playing === {playing}", arg=handle,
                                       timeout=60_000)   # a hang guard, not a time
            except Exception:  # noqa: BLE001
                problems.append(f"{_where(file, k)}: {key!r} on Play did not "
                                f"{'play' if playing == 'true' else 'pause'} it")
        # The slider steps one frame with an arrow key and shows its time.
        slider = div.locator("input.dq8-replay-slider")
        slider.focus()
        page.keyboard.press("Home")
        first = _state(tab, k)
        page.keyboard.press("ArrowRight")
        second = _state(tab, k)
        interval = float(div.get_attribute("data-interval-ms"))
        step = _clock_seconds(second) - _clock_seconds(first)
        if (first["frame"], second["frame"]) != (0, 1) or abs(step - interval / 1000) > 1e-6:
            problems.append(f"{_where(file, k)}: Home then an arrow key on the slider show "
                            f"frames {first['frame']} and {second['frame']} "
                            f"({first['clock']}, {second['clock']}), not 0 and 1")
        if slider.get_attribute("aria-valuetext") != second["clock"]:
            problems.append(f"{_where(file, k)}: the slider does not tell its time to a "
                            f"screen reader (aria-valuetext)")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_no_request_leaves_127_0_0_1_and_no_error(tabs, file):
    tab = tabs(file)
    assert tab.url in tab.requests, "the request recorder saw nothing"
    assert not tab.external, f"{_where(file)} asks the network for: {tab.external}"
    errors = [e for e in tab.console_errors + tab.page_errors
              if not harmless(e, {**HARMLESS_CONSOLE_ERRORS, **HARMLESS_PAGE_ERRORS})]
    assert not errors, f"{_where(file)}: errors: {errors}"


def _dark(tab):
    """The page in dark mode, as the theme's switch sets it."""
    tab.page.evaluate("""() => { localStorage.setItem('mode', 'dark');
        document.documentElement.dataset.mode = 'dark';
        document.documentElement.dataset.theme = 'dark'; }""")
    # The players follow the theme: wait for it (a condition, not a time;
    # the timeout only stops a hang).
    tab.page.wait_for_function("() => [...document.querySelectorAll('div.dq8-replay')]"
                               ".every(div => div.dataset.palette === 'dark')", timeout=60_000)


@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_screenshots_of_every_replay_in_light_and_dark_mode(tabs, file):
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    name = file.replace("/", "-")
    problems = []
    for mode in ("light", "dark"):
        tab = tabs(file, LAPTOP, mode)
        if mode == "dark":
            _dark(tab)
        for k in range(_replays(tab).count()):
            div = _replays(tab).nth(k)
            reach(div)
            pixels = _pixels(tab, k)
            brightness = sum(pixels["background"]) / 3
            if _state(tab, k)["palette"] != mode or (brightness < 128) != (mode == "dark"):
                problems.append(f"{_where(file, k)}: in {mode} mode the view's background is "
                                f"{pixels['background']}")
            if pixels["drawn"] < 0.01:
                problems.append(f"{_where(file, k)}: blank in {mode} mode")
            plot = tab.page.evaluate(_PLOT_PIXELS_JS, div.element_handle())
            if plot and (sum(plot["background"]) / 3 < 128) != (mode == "dark"):
                problems.append(f"{_where(file, k)}: in {mode} mode the plot's background is "
                                f"{plot['background']}")
            div.screenshot(path=str(SCREENSHOTS / f"replay-{name}-{k + 1}-{mode}.png"))
    assert not problems, "\n".join(problems)


# ------------------------------------------------------------ sweeps, plots --

# The plot's pixels: a checksum and a corner (its background); null without a plot.
_PLOT_PIXELS_JS = """
(div) => {
  const canvas = div.querySelector('canvas.dq8-replay-plot-canvas');
  if (!canvas) return null;
  const pixels = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
  let sum = 0;
  for (let i = 0; i < pixels.length; i += 4)
    sum = (sum * 31 + pixels[i] + 7 * pixels[i + 1] + 13 * pixels[i + 2]) % 1000000007;
  return {checksum: sum, background: [pixels[0], pixels[1], pixels[2]]};
}
"""


def _sweeps(tab):
    """(index, div) of each sweep of the page, each scrolled into view in turn."""
    indices = [k for k, div in enumerate(_replays(tab).all()) if int(div.get_attribute("data-runs")) > 1]
    for k in indices:
        div = _replays(tab).nth(k)
        reach(div)
        yield k, div


def _parameter(tab, k):
    return tab.page.evaluate("(div) => div.dq8Player.data.parameter", _replays(tab).nth(k).element_handle())


def _value_text(parameter, index):
    unit = f" {parameter['unit']}" if parameter["unit"] else ""
    return f"{parameter['name'].replace('_', '')} = {parameter['labels'][index]}{unit}"


def test_the_lesson_has_its_three_sweeps():
    assert (HTML / "index.html").is_file(), "build the book first: make book"
    html = (HTML / "notebooks/dq8_optimization_based_robot_control.html").read_text()
    payloads = re.findall(r'<script type="application/json" class="dq8-replay-data">(.*?)</script>',
                          html, re.S)
    names = {data["parameter"]["name"] for data in map(json.loads, payloads) if data["parameter"]}
    assert names == LESSON_SWEEPS, f"the lesson's sweeps: {names}"


@pytest.mark.parametrize("file", SWEEP_PAGES)
def test_moving_the_parameter_slider_changes_the_scene_and_the_plot_and_keeps_the_time(tabs, file):
    tab = tabs(file)
    page = tab.page
    problems = []
    for k, div in _sweeps(tab):
        parameter, start = _parameter(tab, k), _state(tab, k)["run"]
        # An early time, where the runs differ most: set with the time slider.
        page.evaluate("(div) => { const s = div.querySelector('input.dq8-replay-slider');"
                      " s.value = '12'; s.dispatchEvent(new Event('input')); }", div.element_handle())
        run_slider = div.locator("input.dq8-replay-run-slider")
        run_slider.focus()
        page.keyboard.press("Home")
        seen = [(_state(tab, k), _pixels(tab, k)["checksum"],
                 page.evaluate(_PLOT_PIXELS_JS, div.element_handle())["checksum"])]
        for _ in range(len(parameter["values"]) - 1):
            page.keyboard.press("ArrowRight")
            seen.append((_state(tab, k), _pixels(tab, k)["checksum"],
                         page.evaluate(_PLOT_PIXELS_JS, div.element_handle())["checksum"]))
        for index, (state, scene, plot) in enumerate(seen):
            where = f"{_where(file, k)}, {_value_text(parameter, index)}"
            if state["run"] != index or state["runSlider"] != index:
                problems.append(f"{where}: the arrow keys gave run {state['run']}, not {index}")
            if (state["frame"], state["clock"]) != (12, "t = 0.48 s"):
                problems.append(f"{where}: the time moved to frame {state['frame']} ({state['clock']})")
            expected = _value_text(parameter, index)
            if state["runValueText"] != expected or state["runShown"] != expected:
                problems.append(f"{where}: the slider tells {state['runValueText']!r} and shows "
                                f"{state['runShown']!r}, not {expected!r}")
            if not (state["sentence"] or "").startswith(f"Shown: {expected}."):
                problems.append(f"{where}: the description says {state['sentence']!r}")
            if index and (scene, plot) == seen[index - 1][1:]:
                problems.append(f"{where}: neither the scene nor the plot changed")
        if seen[0][1] == seen[-1][1] or seen[0][2] == seen[-1][2]:
            problems.append(f"{_where(file, k)}: the first and the last run draw the same "
                            f"{'scene' if seen[0][1] == seen[-1][1] else 'plot'}")
        page.evaluate("([div, run]) => div.dq8Player.setRun(run)", [div.element_handle(), start])
    assert not problems, "\n".join(problems)


# Every run in turn, twice: each input event draws the new run's 3D view
# before it returns, without waiting for an animation frame (how long it
# takes is `make bench`'s: a time is no test's, issue 27).
_SWITCH_JS = """
(div) => {
  const player = div.dq8Player, slider = div.querySelector('input.dq8-replay-run-slider');
  const start = player.run, switches = [];
  for (let round = 0; round < 2; round++) {
    for (let index = 0; index < player.runs.length; index++) {
      const next = (start + 1 + index) % player.runs.length, drawn = player.rendered;
      slider.value = String(next);
      slider.dispatchEvent(new Event('input'));
      if (player.run !== next) return {error: `run ${player.run} shown, not ${next}`};
      if (player.rendered === drawn) return {error: `the switch to run ${next} drew nothing at once`};
      switches.push(next);
    }
  }
  return {switches};
}
"""


@pytest.mark.parametrize("file", SWEEP_PAGES)
def test_switching_the_parameter_redraws_at_once(tabs, file):
    tab = tabs(file)
    for k, div in _sweeps(tab):
        result = tab.page.evaluate(_SWITCH_JS, div.element_handle())
        assert "error" not in result, f"{_where(file, k)}: {result.get('error')}"
        runs = len(_parameter(tab, k)["values"])
        assert len(result["switches"]) == 2 * runs, result


# Play from the start for ms of the manual clock, one frame at a time; at
# each frame, the cursor's position against the plot's x of that frame's time.
_CURSOR_JS = """
async ([div, ms]) => {
  const player = div.dq8Player, plot = player.plot, records = [];
""" + MANUAL_CLOCK + """
  try {
    player.pause();
    player.setFrame(0);
    clock.frame();
    player.play();
    for (let t = 0; t < ms; t += player.data.interval_ms) {
      clock.step(player.data.interval_ms);
      const box = plot.cursor.getBoundingClientRect(), area = plot.box.getBoundingClientRect();
      records.push({frame: player.frame, drawn: box.left + box.width / 2 - area.left - plot.box.clientLeft,
                    expected: plot.xOf(player.timeOf(player.frame)), left: plot.area().left,
                    right: plot.area().right});
    }
    player.pause();
  } finally {
    clock.restore();
  }
  return records;
}
"""


@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_the_plot_cursor_follows_play(tabs, file):
    tab = tabs(file)
    problems, plots = [], 0
    for k in range(_replays(tab).count()):
        div = _replays(tab).nth(k)
        if not tab.page.evaluate("(div) => !!div.dq8Player.plot", div.element_handle()):
            continue
        plots += 1
        reach(div)
        records = tab.page.evaluate(_CURSOR_JS, [div.element_handle(), 1000])
        if len(records) < 5:
            problems.append(f"{_where(file, k)}: {len(records)} frames in 1 s of Play (manual clock)")
            continue
        off = [r for r in records if abs(r["drawn"] - r["expected"]) > 1.0]
        if off:
            problems.append(f"{_where(file, k)}: the cursor is not at the frame's time: {off[:3]}")
        first, last = records[0], records[-1]
        if not first["left"] <= first["drawn"] < last["drawn"] <= last["right"]:
            problems.append(f"{_where(file, k)}: the cursor went from x = {first['drawn']:.1f} to "
                            f"{last['drawn']:.1f} px (the plot spans {first['left']} to {first['right']})")
        if last["frame"] <= first["frame"] + 10:
            problems.append(f"{_where(file, k)}: Play moved from frame {first['frame']} to {last['frame']}")
    if file == "notebooks/dq8_optimization_based_robot_control":
        assert plots >= 3, f"the lesson's sweeps have plots: {plots} found"
    assert not problems, "\n".join(problems)


_SWITCH_WHILE_PLAYING_JS = """
async (div) => {
  const player = div.dq8Player, slider = div.querySelector('input.dq8-replay-run-slider');
""" + MANUAL_CLOCK + """
  try {
    player.setFrame(0);
    player.play();
    clock.step(400);
    const before = player.frame, next = (player.run + 1) % player.runs.length;
    slider.value = String(next);
    slider.dispatchEvent(new Event('input'));
    const after = player.frame, playing = player.playing;
    clock.step(300);
    const later = player.frame;
    player.pause();
    return {before, after, playing, later, run: player.run, next};
  } finally {
    clock.restore();
  }
}
"""


@pytest.mark.parametrize("file", SWEEP_PAGES)
def test_switching_while_playing_keeps_playing_from_the_same_time(tabs, file):
    tab = tabs(file)
    problems = []
    for k, div in _sweeps(tab):
        r = tab.page.evaluate(_SWITCH_WHILE_PLAYING_JS, div.element_handle())
        if r["run"] != r["next"] or not r["playing"] or r["after"] != r["before"] or r["later"] <= r["after"]:
            problems.append(f"{_where(file, k)}: switching while playing gave {r}")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("file", SWEEP_PAGES)
def test_the_parameter_slider_is_reachable_labelled_and_described(tabs, file):
    tab = tabs(file)
    page = tab.page
    problems = []
    for k, div in _sweeps(tab):
        parameter = _parameter(tab, k)
        spoken = parameter["name"].replace("_", "")
        div.locator("button.dq8-replay-reset").focus()
        page.keyboard.press("Tab")
        focused = page.evaluate("() => [document.activeElement.className,"
                                " [...(document.activeElement.labels || [])].map(l => l.textContent)]")
        if focused != ["dq8-replay-run-slider", [spoken]]:
            problems.append(f"{_where(file, k)}: Tab from Reset view reaches {focused}, "
                            f"not the slider labelled {spoken!r}")
        described = page.evaluate(
            "(div) => document.getElementById(div.querySelector('canvas.dq8-replay-canvas')"
            ".getAttribute('aria-describedby')).textContent", div.element_handle())
        values = ", ".join(parameter["labels"][:-1]) + " and " + parameter["labels"][-1]
        if f"one for each value of {spoken}: {values}" not in described:
            problems.append(f"{_where(file, k)}: the description does not name {spoken} and "
                            f"its values {values}: {described!r}")
    assert not problems, "\n".join(problems)


def test_a_browser_without_decompression_says_so_and_keeps_the_description(browser, site):
    """The data is deflated; a browser without DecompressionStream (older than
    Chrome 80, Firefox 113, Safari 16.4) gets a sentence instead of a blank view."""
    context = browser.new_context(viewport=LAPTOP, service_workers="block")
    try:
        context.add_init_script("delete window.DecompressionStream;")
        context.route("**/*", lambda route: route.continue_() if route.request.url.startswith(site)
                      else route.abort())
        page = context.new_page()
        errors = []
        page.on("pageerror", lambda error: errors.append(str(error)))
        page.goto(f"{site}/{REPLAY_PAGES[0]}.html", wait_until="load")
        page.wait_for_function("() => document.querySelectorAll('.dq8-replay-error').length"
                               " === document.querySelectorAll('div.dq8-replay').length", timeout=120_000)  # a hang guard
        shown = page.evaluate("() => [...document.querySelectorAll('div.dq8-replay')].map(d => ["
                              "d.querySelector('.dq8-replay-error').textContent,"
                              " !!d.querySelector('canvas'),"
                              " d.querySelector('.dq8-replay-error').nextElementSibling.className])")
        for message, canvas, after in shown:
            assert "cannot unpack the replay" in message and "DecompressionStream" in message
            assert not canvas and after == "dq8-replay-description"
        assert not errors, errors
    finally:
        context.close()


# ------------------------------------------------- the page's scroll, touch --

LESSON = "notebooks/dq8_optimization_based_robot_control"
# The view's camera and the page's scroll, read together.
_VIEW_JS = """
(div) => ({camera: div.dq8Player.camera.position.toArray().map(x => +x.toFixed(6)),
           zoom: div.dq8Player.camera.zoom, scroll: document.scrollingElement.scrollTop,
           hint: div.querySelector('.dq8-replay-hint').classList.contains('dq8-shown')})
"""


def _view(page, div):
    return page.evaluate(_VIEW_JS, div.element_handle())


def _centre(page, div):
    div.locator("canvas.dq8-replay-canvas").evaluate("c => c.scrollIntoView({block: 'center'})")
    div.locator("button.dq8-replay-reset").click()
    box = div.locator("canvas.dq8-replay-canvas").bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def _changed(page, div, home):
    """The view once its camera differs from ``home`` (or as it is after a guard time)."""
    try:
        page.wait_for_function(
            "([d, camera, zoom]) => d.dq8Player.camera.zoom !== zoom || d.dq8Player.camera.position"
            ".toArray().map(x => +x.toFixed(6)).some((x, i) => x !== camera[i])",
            arg=[div.element_handle(), home["camera"], home["zoom"]], timeout=10_000)   # a guard
    except Exception:  # noqa: BLE001 - the assertion after it says what happened
        pass
    return _view(page, div)


def _scrolled(page, before):
    try:
        page.wait_for_function(f"() => document.scrollingElement.scrollTop !== {before}",
                               timeout=10_000)   # a guard against a hang, not a timing
    except Exception:  # noqa: BLE001 - the assertion below says what happened
        pass
    return page.evaluate("() => document.scrollingElement.scrollTop")


_SCROLL_AT_REST_JS = """() => new Promise(resolve => {
    // A fling goes on after the finger lifts: the scroll is at rest once it
    // has not changed for ten frames in a row.
    let last = null, same = 0;
    const frame = () => {
        const top = document.scrollingElement.scrollTop;
        same = top === last ? same + 1 : 0;
        last = top;
        if (same >= 10) resolve(top); else requestAnimationFrame(frame);
    };
    requestAnimationFrame(frame);
})"""


def _scroll_at_rest(page):
    return page.evaluate(_SCROLL_AT_REST_JS)


def _lesson_as_loaded(browser, site, **options):
    """The lesson in a context of its own, from its first parse: nothing
    started by the test (the ``tabs`` fixture starts every replay)."""
    context = browser.new_context(service_workers="block", **options)
    context.route("**/*", lambda route: route.continue_() if route.request.url.startswith(site)
                  else route.abort())
    page = context.new_page()
    page.goto(f"{site}/{LESSON}.html", wait_until="domcontentloaded", timeout=120_000)
    page.wait_for_function("() => window.DQ8Replay && document.querySelectorAll('div.dq8-replay').length",
                           timeout=120_000)
    return context, page


def _started(page, div):
    div.evaluate("d => d.scrollIntoView({block: 'center'})")
    page.wait_for_function("(d) => d.dq8Player && d.dq8Player.rendered > 0", arg=div.element_handle(),
                           timeout=120_000)     # a guard against a hang: a loaded machine is slow


@pytest.fixture(scope="module")
def laptop_page(browser, site):
    context, page = _lesson_as_loaded(browser, site, viewport=LAPTOP)
    yield page
    context.close()


def test_the_wheel_scrolls_the_page_and_zooms_the_view_only_with_ctrl_or_after_a_click(laptop_page):
    page = laptop_page
    div = page.locator("div.dq8-replay").first
    _started(page, div)
    # The wheel alone: the page scrolls, the view stays, and the hint says how to zoom.
    x, y = _centre(page, div)
    page.mouse.move(x, y)
    home = _view(page, div)
    page.mouse.wheel(0, 240)
    after = _scrolled(page, home["scroll"])
    shown = _view(page, div)
    assert after > home["scroll"], f"the wheel over a replay did not scroll the page ({after})"
    assert (shown["camera"], shown["zoom"]) == (home["camera"], home["zoom"]), \
        "the wheel alone moved the view"
    assert shown["hint"], "no hint says how to zoom"
    hint = div.locator(".dq8-replay-hint").text_content()
    assert "scroll to zoom" in hint and ("Ctrl" in hint or "⌘" in hint), hint
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOTS / "replay-wheel-scrolls-the-page.png"))
    # Ctrl and the wheel: the view zooms and the page stays.
    x, y = _centre(page, div)
    page.mouse.move(x, y)
    home = _view(page, div)
    page.keyboard.down("Control")
    page.mouse.wheel(0, -240)
    page.keyboard.up("Control")
    zoomed = _changed(page, div, home)
    assert (zoomed["camera"], zoomed["zoom"]) != (home["camera"], home["zoom"]), "Ctrl+wheel did not zoom"
    assert zoomed["scroll"] == home["scroll"], "Ctrl+wheel scrolled the page"
    page.screenshot(path=str(SCREENSHOTS / "replay-ctrl-wheel-zooms.png"))
    # After a click into the view the wheel zooms; after a click outside it scrolls again.
    x, y = _centre(page, div)
    page.mouse.click(x, y)
    home = _view(page, div)
    page.mouse.wheel(0, -240)
    clicked = _changed(page, div, home)
    assert clicked["zoom"] != home["zoom"] or clicked["camera"] != home["camera"], \
        "after a click into the view the wheel did not zoom"
    assert clicked["scroll"] == home["scroll"], "after a click into the view the wheel scrolled the page"
    description = div.locator(".dq8-replay-description").bounding_box()
    page.mouse.click(description["x"] + 5, description["y"] + 5)
    page.mouse.move(x, y)
    page.mouse.wheel(0, 240)
    assert _scrolled(page, clicked["scroll"]) > clicked["scroll"], \
        "after a click outside the view the wheel did not scroll the page again"


@pytest.fixture(scope="module")
def touch_page(browser, site):
    """The lesson on a phone with a touch screen, as loaded."""
    from book_pages import PHONE

    context, page = _lesson_as_loaded(browser, site, viewport=PHONE, has_touch=True, is_mobile=True,
                                      device_scale_factor=1)
    yield page
    context.close()


_STARTED_JS = """() => [...document.querySelectorAll('div.dq8-replay')].map(d => ({
  started: !!d.dq8Starting || !!d.dq8Player || !!d.querySelector('canvas'),
  top: d.getBoundingClientRect().top, bottom: d.getBoundingClientRect().bottom}))"""


def test_a_replay_starts_only_when_it_comes_near_the_view(touch_page):
    page = touch_page
    height = page.viewport_size["height"]
    # Every replay has been handed to the player (DQ8Replay.mount), and the
    # page has done its loading work: a replay that starts at load has begun.
    page.wait_for_function("() => [...document.querySelectorAll('div.dq8-replay')].every(d => d.dq8Started)"
                           " && document.readyState === 'complete'", timeout=120_000)
    replays = page.evaluate(_STARTED_JS)
    far = [k for k, r in enumerate(replays) if r["top"] > 3 * height or r["bottom"] < -2 * height]
    assert far, f"no replay far from the view to check: {replays}"
    early = [k + 1 for k in far if replays[k]["started"]]
    assert not early, f"replays {early}, far from the view, started at load"
    last = page.locator("div.dq8-replay").nth(far[-1])
    _started(page, last)
    assert "dq8-live" in (last.get_attribute("class") or ""), "a drawn replay is not marked dq8-live"
    others = page.evaluate(_STARTED_JS)
    assert not others[far[0]]["started"] or far[0] == far[-1], \
        "scrolling to one replay started another far from the view"


def _touch(cdp, kind, points):
    cdp.send("Input.dispatchTouchEvent", {"type": kind,
                                          "touchPoints": [{"x": x, "y": y, "id": i} for i, (x, y) in points]})


def test_one_finger_scrolls_the_page_and_two_fingers_turn_and_zoom_the_view(touch_page):
    page = touch_page
    div = page.locator("div.dq8-replay").first
    _started(page, div)
    cdp = page.context.new_cdp_session(page)
    box = div.locator("canvas.dq8-replay-canvas").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    # One finger up over the view: the page scrolls, the view stays.
    home = _view(page, div)
    _touch(cdp, "touchStart", [(0, (x, y + 60))])
    for k in range(1, 11):
        _touch(cdp, "touchMove", [(0, (x, y + 60 - 12 * k))])
    _touch(cdp, "touchEnd", [])
    after = _scrolled(page, home["scroll"])
    moved = _view(page, div)
    assert after > home["scroll"], "one finger over a replay did not scroll the page"
    assert (moved["camera"], moved["zoom"]) == (home["camera"], home["zoom"]), \
        "one finger over a replay moved the view"
    _scroll_at_rest(page)
    # Two fingers, moving sideways and apart: the view turns and zooms, the page stays.
    box = div.locator("canvas.dq8-replay-canvas").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    home = _view(page, div)
    _touch(cdp, "touchStart", [(0, (x - 40, y)), (1, (x + 40, y))])
    for k in range(1, 11):
        _touch(cdp, "touchMove", [(0, (x - 40 + 3 * k, y)), (1, (x + 40 + 9 * k, y))])
    _touch(cdp, "touchEnd", [])
    turned = _changed(page, div, home)
    assert turned["camera"] != home["camera"], "two fingers did not turn the view"
    assert turned["zoom"] != home["zoom"] or not div.evaluate("d => d.dq8Player.camera.isOrthographicCamera"), \
        "two fingers moving apart did not zoom the view"
    assert _scroll_at_rest(page) == home["scroll"], "two fingers over a replay scrolled the page"


# --------------------------------------------------------------- JupyterLab --

LAB_NOTEBOOK = [
    "import numpy as np\nfrom dqrobotics import j_\nfrom robots import SevenDofPlanarRobotDH\n"
    "from robots.replay import Plot, Target, replay_robot, replay_sweep\n"
    "robot = SevenDofPlanarRobotDH.kinematics()\ntimes = 0.01 * np.arange(401)\n"
    "q = np.outer(times, np.full(7, 0.1))",
    "replay_robot(robot, times, q, scene=[Target(7 * j_)], title='top')",
    "replay_robot(robot, times, q, camera='oblique', title='oblique')",
    "replay_sweep('g', {g: replay_robot(robot, times, g * q, scene=[Target(7 * j_)], title='sweep',\n"
    "                                   plot=Plot('q1 [rad]', {'q1': g * q[:, 0]}, marks={'limit': 0.3}))\n"
    "                   for g in (1.0, 2.0, 3.0)})",
]
LAB_REPLAYS = 3
# JupyterLab's own messages that say nothing about the replays, each with why.
HARMLESS_LAB_CONSOLE_ERRORS = {
    r"^Could not restore the debugger state: Canceled future for debug_request":
        "JupyterLab's debugger asks a new kernel for its state; the test shuts the "
        "kernel down (the replays need none), which cancels a request that a loaded "
        "machine has not answered yet",
}


def test_replays_play_in_jupyterlab_with_no_network(browser, tmp_path):
    """Three replay outputs in one notebook (the first carries the player,
    the others use it) play in JupyterLab, offline, and follow its dark theme; with the kernel
    shut down, the sweep's slider still switches the run, the plot follows
    it, and its cursor follows Play."""
    import nbformat

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in LAB_NOTEBOOK])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, tmp_path / "replay.ipynb")
    (tmp_path / "state").mkdir()
    with JupyterServer("lab", tmp_path, tmp_path / "state") as lab:
        _play_in_jupyterlab(browser, lab.base, lab.token)


def _play_in_jupyterlab(browser, base, token):
    context = None
    try:
        context = browser.new_context(viewport={"width": 1280, "height": 1400})
        external, errors = [], []

        def route(request_route):
            url = request_route.request.url
            if url.startswith(base + "/"):
                request_route.continue_()
            else:
                external.append(url)
                request_route.abort()

        context.route("**/*", route)
        page = context.new_page()
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(f"{base}/lab/tree/replay.ipynb?token={token}", timeout=120_000)
        page.wait_for_function("() => window.jupyterapp && document.querySelector('.jp-Notebook')",
                               timeout=120_000)
        # The notebook's kernel (the course's, from JUPYTER_PATH) has started.
        page.wait_for_function(
            "() => { const w = window.jupyterapp.shell.currentWidget;"
            " const k = w && w.sessionContext && w.sessionContext.session"
            " && w.sessionContext.session.kernel; return k && k.status === 'idle'; }",
            timeout=120_000)
        page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
        page.wait_for_function(f"() => document.querySelectorAll('div.dq8-replay').length === {LAB_REPLAYS}"
                               " && window.DQ8Replay", timeout=120_000)
        library = page.evaluate("() => document.querySelectorAll('script.dq8-replay-library').length")
        assert library == 1, f"{library} of the {LAB_REPLAYS} replay outputs carry the player, not 1"
        # A replay starts near the view; these are all used below.
        page.evaluate("() => document.querySelectorAll('div.dq8-replay').forEach(d => DQ8Replay.start(d))")
        page.wait_for_function(
            f"() => document.querySelectorAll('div.dq8-replay').length === {LAB_REPLAYS} && "
            "[...document.querySelectorAll('div.dq8-replay')].every(d => d.dq8Player && d.dq8Player.rendered > 0)",
            timeout=120_000)
        # From here on no kernel: everything the outputs do, they do alone.
        page.evaluate("() => window.jupyterapp.shell.currentWidget.sessionContext.session.kernel.shutdown()")
        page.wait_for_function(
            "() => { const s = window.jupyterapp.shell.currentWidget.sessionContext.session;"
            " return !s || !s.kernel || ['dead', 'unknown'].includes(s.kernel.status)"
            " || s.kernel.isDisposed; }", timeout=60_000)

        class LabTab:   # what _pixels and _state need
            pass
        tab = LabTab()
        tab.page = page

        def theme(name, light):
            # JupyterLab follows the browser's colour scheme (its adaptive
            # theme, as the course ships it): the scheme changes the theme.
            page.emulate_media(color_scheme="light" if light == "true" else "dark")
            page.wait_for_function(f"() => document.body.dataset.jpThemeLight === '{light}'",
                                   timeout=60_000)
            palette = "light" if light == "true" else "dark"   # the replays follow it
            page.wait_for_function("(palette) => [...document.querySelectorAll('div.dq8-replay')]"
                                   ".every(div => div.dataset.palette === palette)", arg=palette,
                                   timeout=60_000)

        # First, as it changes nothing (JupyterLab's commands are recorded, not run).
        _only_the_players_keys(page, page.locator("div.dq8-replay").nth(2))
        theme("JupyterLab Light", "true")
        for k in range(LAB_REPLAYS):
            assert _pixels(tab, k)["drawn"] > 0.01, f"JupyterLab: replay {k + 1} is blank"
            assert _state(tab, k)["palette"] == "light"
        problems, _ = _check_playback(tab, "JupyterLab", 0)
        assert not problems, "\n".join(problems)
        # The keyboard is the replay's, not JupyterLab's: an arrow key turns the view.
        view = page.locator("div.dq8-replay").first.locator("canvas.dq8-replay-canvas")
        reach(view)
        turned = _pixels(tab, 0)["checksum"]
        view.focus()
        page.keyboard.press("ArrowRight")
        assert _pixels(tab, 0)["checksum"] != turned, "JupyterLab took the arrow key from the view"
        page.keyboard.press("0")
        # The sweep: the slider from the keyboard switches the run and the plot.
        sweep = page.locator("div.dq8-replay").nth(2)
        reach(sweep)
        before = (_pixels(tab, 2)["checksum"],
                  page.evaluate(_PLOT_PIXELS_JS, sweep.element_handle())["checksum"])
        sweep.locator("input.dq8-replay-run-slider").focus()
        page.keyboard.press("ArrowRight")
        state = _state(tab, 2)
        after = (_pixels(tab, 2)["checksum"],
                 page.evaluate(_PLOT_PIXELS_JS, sweep.element_handle())["checksum"])
        assert state["run"] == 1 and state["runValueText"] == "g = 2", state
        assert after[0] != before[0] and after[1] != before[1], "the sweep's run did not switch"
        records = page.evaluate(_CURSOR_JS, [sweep.element_handle(), 800])
        assert len(records) >= 5 and records[-1]["drawn"] > records[0]["drawn"], records[-3:]
        assert all(abs(r["drawn"] - r["expected"]) <= 1.0 for r in records), records[:3]
        theme("JupyterLab Dark", "false")
        for k in range(LAB_REPLAYS):
            assert _state(tab, k)["palette"] == "dark", "JupyterLab's dark theme is not followed"
            assert sum(_pixels(tab, k)["background"]) / 3 < 128
        assert sum(page.evaluate(_PLOT_PIXELS_JS, sweep.element_handle())["background"]) / 3 < 128
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        page.locator("div.dq8-replay").first.screenshot(path=str(SCREENSHOTS / "replay-jupyterlab-dark.png"))
        assert not external, f"JupyterLab with replays asked the network for {external}"
        errors = [e for e in errors if not harmless(e, HARMLESS_LAB_CONSOLE_ERRORS)]
        assert not errors, f"console errors in JupyterLab: {errors}"

    finally:
        if context is not None:
            context.close()


# JupyterLab's commands, recorded and not run: what a key reached.
_PROBE_COMMANDS_JS = """() => {
  const commands = window.jupyterapp.commands;
  window.dq8Commands = [];
  window.dq8Execute = window.dq8Execute || commands.execute;
  commands.execute = (id, args) => { window.dq8Commands.push(id); return Promise.resolve(); };
  window.dq8Keys = [];       // the keys that reached the document, where JupyterLab listens
  document.addEventListener('keydown', (event) => window.dq8Keys.push(event.key));
}"""
_RESTORE_COMMANDS_JS = "() => { window.jupyterapp.commands.execute = window.dq8Execute; }"
# The page's keys, the key each sends, and what they run in JupyterLab (its
# default shortcuts; Escape's depends on the notebook's mode, so only its
# arrival is checked).
LAB_KEYS = {"Control+s": ("s", {"docmanager:save"}), "Escape": ("Escape", None),
            "Shift+Enter": ("Enter", {"runmenu:run", "notebook:run-cell-and-select-next"})}


def _only_the_players_keys(page, sweep):
    """Every replay control keeps its own keys and lets JupyterLab's through."""
    assert not page.locator(".dq8-replay [data-lm-suppress-shortcuts]").count(), \
        "a replay still blocks every JupyterLab shortcut (data-lm-suppress-shortcuts)"
    page.evaluate(_PROBE_COMMANDS_JS)
    controls = {"the view": ("canvas.dq8-replay-canvas", ["ArrowDown", "ArrowRight", " ", "+"]),
                "Play": ("button.dq8-replay-play", [" "]),
                "the time slider": ("input.dq8-replay-slider", ["ArrowRight", "ArrowDown", "Home"]),
                "the run slider": ("input.dq8-replay-run-slider", ["ArrowLeft", "End"])}
    problems = []
    for name, (selector, own) in controls.items():
        control = sweep.locator(selector)
        for key, (sent, commands) in LAB_KEYS.items():
            page.evaluate("() => { window.dq8Commands.length = 0; window.dq8Keys.length = 0; }")
            control.focus()
            for mine in own:           # the player's keys: they stay the player's
                page.keyboard.press(mine)
            # (Lumino runs a shortcut's command within the key's event, so a
            # command the keys above ran would be recorded by now.)
            ran, reached = page.evaluate("() => [[...window.dq8Commands], [...window.dq8Keys]]")
            if ran or reached:
                problems.append(f"{own} on {name} reached JupyterLab: keys {reached}, commands {ran}")
            page.keyboard.press(key)
            try:
                page.wait_for_function(f"() => window.dq8Keys.includes({sent!r})"
                                       + (" && window.dq8Commands.length > 0" if commands else ""),
                                       timeout=10_000)  # a guard
            except Exception:  # noqa: BLE001 - reported below
                pass
            ran, reached = page.evaluate("() => [[...window.dq8Commands], [...window.dq8Keys]]")
            if sent not in reached:
                problems.append(f"{key} on {name} did not reach the page: {reached}")
            elif commands and not commands & set(ran):
                problems.append(f"{key} on {name} ran {ran}, not {sorted(commands)}")
    page.evaluate(_RESTORE_COMMANDS_JS)
    # The player's keys above moved the sweep: put it back as it opened.
    sweep.evaluate("d => { const p = d.dq8Player; p.pause(); p.setRun(p.data.parameter.initial);"
                   " p.setFrame(0); p.resetView(); }")
    assert not problems, "\n".join(problems)



# ------------------------------------------------- the saved lesson, reopened --

SAVED_LESSON_BYTES = 1_000_000      # issue 26: the lesson saved after Run All, at most 1 MB
LESSON_NOTEBOOK = HTML.parents[1] / "notebooks" / "dq8_optimization_based_robot_control.ipynb"


@pytest.fixture(scope="module")
def saved_lesson(tmp_path_factory):
    """The lesson after Run All in a fresh kernel, saved with every output (as
    JupyterLab saves it) and trusted, as a notebook its user saved is."""
    import subprocess
    import sys
    from pathlib import Path

    import nbformat
    from nbclient import NotebookClient

    folder = tmp_path_factory.mktemp("saved-lesson")
    nb = nbformat.read(LESSON_NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",      # a guard against a hang
                   resources={"metadata": {"path": str(LESSON_NOTEBOOK.parent)}}).execute()
    path = folder / "lesson.ipynb"
    nbformat.write(nb, path)
    jupyter = Path(sys.executable).parent / "jupyter"
    subprocess.run([str(jupyter), "trust", str(path)], check=True, capture_output=True)
    subprocess.run([str(jupyter), "nbconvert", "--to", "html", str(path)], check=True,
                   capture_output=True)
    return path


def test_the_saved_lesson_carries_the_player_once_and_stays_under_1_MB(saved_lesson):
    text = saved_lesson.read_text(encoding="utf-8")
    replays = text.count('class=\\"dq8-replay\\"')
    assert replays >= 4, f"the executed lesson shows {replays} replays"
    assert text.count('class=\\"dq8-replay-library\\"') == 1, "the player should be saved once"
    size = saved_lesson.stat().st_size
    print(f"the lesson saved after Run All: {size} bytes, {replays} replays")
    assert size <= SAVED_LESSON_BYTES, f"the saved lesson is {size} bytes, over {SAVED_LESSON_BYTES}"


def _every_replay_draws(page, where, expected):
    page.wait_for_function(f"() => window.DQ8Replay && document.querySelectorAll('div.dq8-replay')"
                           f".length >= {expected}", timeout=120_000)
    problems = []
    for k in range(page.locator("div.dq8-replay").count()):
        div = page.locator("div.dq8-replay").nth(k)
        div.evaluate("d => d.scrollIntoView({block: 'center'})")    # it starts near the view
        try:
            page.wait_for_function("(d) => d.dq8Player && d.dq8Player.rendered > 0",
                                   arg=div.element_handle(), timeout=60_000)
        except Exception:  # noqa: BLE001 - reported below
            problems.append(f"{where}: replay {k + 1} never drew")
            continue
        tab = type("Tab", (), {"page": page})
        if _pixels(tab, k)["drawn"] < 0.01:
            problems.append(f"{where}: replay {k + 1} is blank")
    return problems


def test_the_saved_lesson_draws_every_replay_as_plain_html(
        browser, saved_lesson, tmp_path):
    from book_pages import served

    expected = saved_lesson.read_text(encoding="utf-8").count('class=\\"dq8-replay\\"')
    problems = []
    context = browser.new_context(viewport={"width": 1280, "height": 1000})
    try:
        with served(saved_lesson.parent) as base:        # nbconvert's page, as Colab shows plain HTML
            page = context.new_page()
            page.goto(f"{base}/lesson.html", wait_until="domcontentloaded", timeout=120_000)
            problems += _every_replay_draws(page, "nbconvert's HTML", expected)
            page.close()
    finally:
        context.close()
    assert not problems, "\n".join(problems)


def test_the_saved_lesson_draws_every_replay_reopened_in_jupyterlab_and_notebook_7(
        browser, saved_lesson, tmp_path):
    expected = saved_lesson.read_text(encoding="utf-8").count('class=\\"dq8-replay\\"')
    problems = []
    context = browser.new_context(viewport={"width": 1280, "height": 1000})
    try:
        for app, url in (("lab", "lab/tree/lesson.ipynb"), ("notebook", "notebooks/lesson.ipynb")):
            (tmp_path / app).mkdir()
            with JupyterServer(app, saved_lesson.parent, tmp_path / app) as server:
                page = context.new_page()
                page.goto(f"{server.base}/{url}?token={server.token}", timeout=120_000)
                problems += _every_replay_draws(page, f"jupyter {app}", expected)
                page.close()
    finally:
        context.close()
    assert not problems, "\n".join(problems)


# --------------------------------------------- what the prose points to --

#: Each feature of a sweep's plot that the lesson's prose asks readers to
#: look at: (parameter, the run's label, the series, the side of the dashed
#: line it crosses to, where the prose says so). 114 px of plot showed them
#: 2 to 4 px tall (issue 36); the zoom must make each at least MIN_FEATURE_PX.
PROSE_FEATURES = [
    ("τη_JL", "1.5", "joint furthest out", "above", "s5-22: joints overshoot, by up to 0.0076"),
    ("τη_JL", "1.9", "joint furthest out", "above", "s5-22: ... and 0.0114 rad"),
    ("η_d", "150", "top wall", "below", "s8-14: at 150 it is 0.1115 m beyond the top wall"),
    ("η_d", "190", "top wall", "below", "s8-14: at 190 ... 0.1416 m at worst"),
]
#: The smallest on-screen size of a feature the prose points to [CSS px]:
#: about the height of a line of the plot's tick labels (11 px), and five
#: times the width of the line that draws it.
MIN_FEATURE_PX = 10

# In the plot's drawn pixels: how far the series' colour (its legend
# swatch's) reaches beyond the dashed line on the given side, in CSS pixels.
# The line's row is where the plot draws it (Plot.yOf): the series, drawn
# over it, hides it wherever a run rests on the line.
_FEATURE_PX_JS = """([div, series, side]) => {
  const plot = div.dq8Player.plot, canvas = plot.canvas;
  const rgb = (el) => getComputedStyle(el).borderTopColor.match(/\\d+/g).slice(0, 3).map(Number);
  const swatches = [...div.querySelectorAll('.dq8-replay-legend .dq8-replay-swatch')];
  const colour = rgb(swatches[plot.spec.series.indexOf(series)]);
  const g = canvas.getContext('2d'), w = canvas.width, h = canvas.height, ratio = h / plot.box.clientHeight;
  const pixels = g.getImageData(0, 0, w, h).data;
  const near = (i) => Math.abs(pixels[i] - colour[0]) + Math.abs(pixels[i + 1] - colour[1])
                      + Math.abs(pixels[i + 2] - colour[2]) < 40;
  const a = plot.area(), line = plot.yOf(plot.spec.marks[0].value);
  const x0 = Math.floor(a.left * ratio), x1 = Math.ceil(a.right * ratio);
  const y0 = Math.ceil((a.top + 1) * ratio), y1 = Math.floor((a.bottom - 1) * ratio);
  let reach = null;
  for (let y = y0; y < y1; y++) {
    for (let x = x0; x < x1; x++) {
      if (!near(4 * (y * w + x))) continue;
      const beyond = side === 'above' ? line - (y + 0.5) / ratio : (y + 0.5) / ratio - line;
      reach = Math.max(reach ?? -Infinity, beyond);
    }
  }
  return {px: reach, zoomed: plot.zoomed, band: plot.band};
}"""


def _sweep_with(tab, name):
    for k in range(_replays(tab).count()):
        parameter = tab.page.evaluate("(d) => d.dq8Player.data.parameter", _replays(tab).nth(k).element_handle())
        if parameter and parameter["name"] == name:
            return _replays(tab).nth(k), parameter
    raise AssertionError(f"no sweep of {name} on the lesson")


def _feature_px(tab, div, parameter, label, series, side):
    run = parameter["labels"].index(label)
    tab.page.evaluate("([d, run]) => d.dq8Player.setRun(run)", [div.element_handle(), run])
    tab.page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    return tab.page.evaluate(_FEATURE_PX_JS, [div.element_handle(), series, side])


@pytest.mark.parametrize("width", ["laptop", "phone"])
def test_what_the_prose_points_to_in_a_plot_is_visible_once_zoomed(tabs, width):
    """The reader presses the plot's zoom (by the keyboard here: Tab to it,
    Space); each feature the prose names is then at least MIN_FEATURE_PX
    beyond the dashed line, measured in the plot's drawn pixels."""
    from book_pages import PHONE

    tab = tabs(LESSON, PHONE) if width == "phone" else tabs(LESSON)
    measured = {}
    for name in dict.fromkeys(f[0] for f in PROSE_FEATURES):
        div, parameter = _sweep_with(tab, name)
        reach(div.locator(".dq8-replay-zoom"))
        zoom = div.locator(".dq8-replay-zoom")
        assert zoom.get_attribute("aria-pressed") == "false", f"{name}: the plot starts zoomed"
        zoom.focus()
        tab.page.keyboard.press("Space")
        assert zoom.get_attribute("aria-pressed") == "true", f"{name}: Space on the zoom did not zoom"
        for feature in (f for f in PROSE_FEATURES if f[0] == name):
            measured[feature] = _feature_px(tab, div, parameter, *feature[1:4])
        zoom.click()       # and back: the whole range again
        assert zoom.get_attribute("aria-pressed") == "false", f"{name}: a click did not zoom out"
        assert not tab.page.evaluate("(d) => d.dq8Player.plot.zoomed", div.element_handle())
        tab.page.evaluate("(d) => d.dq8Player.setRun(d.dq8Player.data.parameter.initial)", div.element_handle())
    small = {f"{f[0]} = {f[1]} ({f[4]})": m for f, m in measured.items()
             if m["px"] is None or m["px"] < MIN_FEATURE_PX}
    assert not small, (f"at {width} width, zoomed, these features the prose points to are drawn "
                       f"under {MIN_FEATURE_PX} px beyond the dashed line: {small}")
