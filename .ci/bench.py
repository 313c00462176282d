"""The course's benchmark: run with `make bench` (not a test: it prints).

1. The replay player's size (loaded once per page), the build time and
   data size of one replay and of a lesson-sized sweep, and the stored poses'
   error bound against a pixel of the default view.
2. Each notebook executed in a fresh kernel from its own folder: total time
   (and the lesson's kernel CPU time, its budget), and for each replay its
   runs, frames, interval, simulated duration, build time (the cell's run
   time) and embedded data.
3. The book built from a clean copy of the repository (notebooks executed),
   then rebuilt after a prose-only edit (a markdown cell changed), then its
   PDF (make pdf): build time, size and pages against their budgets.
4. Every page of the built copy opened in Chromium: bytes of the HTML and of
   everything it loads (scripts, styles, fonts, images), by kind, and the
   heaviest page; for each replay the frames drawn per second while it
   plays, beside two baselines measured in the same seconds (the animation
   frames the page itself got, and a bare page that only redraws a WebGL
   canvas of the same size), the time to draw one, and for each sweep the
   time a switch of the parameter takes to redraw.
5. Loading (the budgets of a lesson usable in 3 s): each page with replays,
   and beside it a plain page of the same build in the same run, opened in a
   fresh context as a reader does who scrolls to the first replay as soon as
   the page has painted: when that replay has drawn, plays, and the main
   thread is free (no long task in the 2 s after: first replay interactive),
   the load event, and the main thread's long tasks until then (the longest,
   and all of them together; budgets 3 s and 200 ms). `python .ci/bench.py load [HTML]` runs this part alone, on
   _build/html by default.
6. Exercise 9's check on held-back-style answers (the walls' rows, beside
   rows that change nothing, or that bind only between two samples): the
   time of each, and the slowest (``python .ci/bench.py checks`` runs this
   part alone).
7. The grader: one grading of the reference, and a class of 30 (the
   reference each) with --jobs 2, in the isolation the machine allows;
   their wall time and the peak memory of the grader's process tree
   (``python .ci/bench.py grading`` runs this part alone).

At the end, every budget measured (a notebook's kernel CPU time, a switch,
the rebuild, the heaviest page) against its limit. `--check` (`make
bench-check`) then fails if one is over: for a quiet machine, never in CI,
whose neighbours' load would decide it (issue 27).
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import nbformat
import numpy as np
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
REPLAY = re.compile(r'data-frames="(\d+)" data-interval-ms="([\d.]+)" data-duration-s="([\d.]+)"'
                    r'[^>]*data-runs="(\d+)"')
LESSON = ROOT / "notebooks" / "dq8_optimization_based_robot_control.ipynb"
#: The kernel CPU time each notebook may take, first cell to last [s].
CPU_BUDGETS = {LESSON: 5.0, ROOT / "notebooks" / "dq8_going_further.ipynb": 5.0}
#: (what, measured, limit, unit) of every budget measured in this run.
BUDGETS = []
KERNEL_CPU_SECONDS = ("import resource as _r\n_u = _r.getrusage(_r.RUSAGE_SELF)\n"
                      "print(_u.ru_utime + _u.ru_stime)")
REPLAY_DATA = re.compile(r'<script type="application/json" class="dq8-replay-data">(.*?)</script>', re.S)


def heading(text):
    print(f"\n== {text}")


def budget(what, measured, limit, unit):
    """Record a measured budget; returns its limit, for the line printed."""
    BUDGETS.append((what, measured, limit, unit))
    return f"limit {limit:g} {unit}"


def report_budgets():
    """Every budget of the run against its limit; returns those over it."""
    heading("budgets")
    for what, measured, limit, unit in BUDGETS:
        verdict = "within" if measured <= limit else "OVER"
        print(f"{verdict:6} {what}: {measured:.2f} {unit} ({limit:g} {unit})")
    return [what for what, measured, limit, _ in BUDGETS if measured > limit]


def replay_library():
    """The player loaded once per page, and a replay built from scratch."""
    import gzip

    from robots import SevenDofPlanarRobotDH
    from robots.replay import (MAX_DATA_BYTES, MAX_SWEEP_BYTES, Plot, library_source,
                               replay_robot, replay_sweep)

    library = library_source().encode()
    heading("replay player (three.js bundle + player, served once from _static)")
    print(f"dq8-replay.js: {len(library) / 1e6:.2f} MB, "
          f"{len(gzip.compress(library, 9)) / 1e6:.2f} MB gzipped")
    robot = SevenDofPlanarRobotDH.kinematics()
    times = 0.01 * np.arange(401)
    q_samples = np.outer(times, np.full(7, 0.1))
    replay = replay_robot(robot, times, q_samples)
    print(f"a 4 s replay of the planar robot (101 frames): built in "
          f"{1000 * replay.build_seconds:.0f} ms, {replay.data_bytes / 1000:.1f} kB of data "
          f"(limit {MAX_DATA_BYTES / 1000:g} kB)")
    print(f"  stored poses: drawn points off by at most "
          f"{1000 * replay.data['encoding']['max_error_m']:.3f} mm; a pixel of the default "
          f"view is {1000 * replay.pixel_m:.1f} mm")
    runs = {gain: replay_robot(robot, times, gain * q_samples,
                               plot=Plot("d [m]", {"a": np.sin(gain * times), "b": np.cos(times)}))
            for gain in (0.5, 1, 2, 5, 20, 100, 150, 190)}
    sweep = replay_sweep("g", runs)
    print(f"a sweep of 8 such runs with a plot of 2 series (the lesson's largest): built in "
          f"{1000 * sweep.build_seconds:.0f} ms, {sweep.data_bytes / 1000:.1f} kB of data "
          f"(limit {MAX_SWEEP_BYTES / 1000:g} kB)")


def exercise_checks():
    """Exercise 9's check on held-back-style answers (issue 36): the walls'
    rows, alone and beside rows that change nothing, or that change it only
    between two samples (accepted, as any sampled check would); the time of
    each and the slowest. The check compares the rows at all 401
    configurations of the two-wall run: these are its costly answers."""
    sys.path.insert(0, str(ROOT / "tests" / "lesson"))
    from exercise_data import I7, LEFT_WALL, N, third_wall, three_walls, two_wall_run

    def with_rows(W_extra, w_extra):
        def constraint(robot, q):
            W, w = three_walls(robot, q)
            return np.vstack([W, W_extra]), np.concatenate([w, w_extra])
        return constraint

    def sum_of_two(robot, q):
        W, w = three_walls(robot, q)
        return np.vstack([W, W[0] + W[1]]), np.append(w, w[0] + w[1])

    cases = {
        "the walls' rows": three_walls,
        "and |qdot_i| <= 1e4 rad/s (14 rows that change nothing)":
            with_rows(np.vstack([I7, -I7]), np.full(2 * N, 1e4)),
        "and one row that changes nothing": with_rows(np.ones((1, N)), np.array([1e4])),
        "and the sum of two of its rows": sum_of_two,
        "and -qdot_7 <= 100 rad/s (binds between samples 29 and 30 only)":
            with_rows(-I7[6:], np.array([100.0])),
    }
    two_wall_run()                                  # the run is the exercise's data
    heading("exercise 9's check (all 401 configurations of the two-wall run)")
    timings = {}
    for name, constraint in cases.items():
        started, cpu = time.perf_counter(), time.process_time()
        correct, _ = third_wall(LEFT_WALL, constraint)
        timings[name] = time.perf_counter() - started
        print(f"{timings[name]:6.2f} s ({time.process_time() - cpu:.2f} s CPU), "
              f"{'accepted' if correct else 'rejected'}: {name}")
    slowest = max(timings, key=timings.get)
    print(f"slowest: {timings[slowest]:.2f} s, {slowest}")


def run_fresh(path):
    """The notebook executed in a fresh kernel, its wall time and the kernel's
    CPU time from the first cell to the last (the budget's measure)."""
    nb = nbformat.read(path, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell(KERNEL_CPU_SECONDS))
    nb.cells.append(nbformat.v4.new_code_cell(KERNEL_CPU_SECONDS))
    started = time.perf_counter()
    NotebookClient(nb, timeout=600, kernel_name="python3", record_timing=True,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    total = time.perf_counter() - started
    cpu = float(nb.cells[-1].outputs[0]["text"]) - float(nb.cells[0].outputs[0]["text"])
    return nb, total, cpu


def execute(path):
    nb, total, cpu = run_fresh(path)
    limit = CPU_BUDGETS.get(path)
    runs = [cpu]
    # CPU time on a shared machine only grows with its noise: a notebook over
    # its budget is over it in every run, so the least of three is compared.
    while limit and len(runs) < 3 and min(runs) > limit:
        runs.append(run_fresh(path)[2])
    budgeted = ""
    if limit:
        budgeted = (f" (least of {len(runs)}: {', '.join(f'{c:.2f}' for c in runs)} s; "
                    + budget(f"{path.name}: kernel CPU time", min(runs), limit, "s") + ")")
    print(f"{path.relative_to(ROOT)}: executed in {total:.1f} s (fresh kernel), "
          f"kernel CPU {cpu:.2f} s{budgeted}")
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            html = output.get("data", {}).get("text/html", "")
            found = REPLAY.search(html)
            if not found:
                continue
            frames, interval, duration, runs = found.groups()
            data = REPLAY_DATA.search(html)[1]
            timing = cell.metadata["execution"]
            build = (datetime.fromisoformat(timing["shell.execute_reply"].rstrip("Z"))
                     - datetime.fromisoformat(timing["iopub.execute_input"].rstrip("Z")))
            kind = f"sweep of {runs} runs" if int(runs) > 1 else "replay"
            print(f"  {kind}: {frames} frames, {float(interval):g} ms apart, "
                  f"{float(duration):g} s simulated, built in {build.total_seconds():.2f} s, "
                  f"{len(data.encode()) / 1000:.1f} kB of data")


#: As make book and make pdf build: figures kept as vector PDF too (Makefile).
BOOK_BUILD_ENV = dict(os.environ, DQ8_PRINT_FIGURES="1")


def build_twice():
    """Clean build of a copy, then a rebuild after a prose-only edit."""
    folder = Path(tempfile.mkdtemp(prefix="dq8-bench-"))
    copy = folder / "book"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns(".venv", "_build", ".git"))
    command = [str(BIN / "jupyter-book"), "build", str(copy), "-W", "-n", "--keep-going"]

    def timed_build():
        started = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       env=BOOK_BUILD_ENV)
        return time.perf_counter() - started

    heading("book build")
    print(f"clean build (executes every notebook): {timed_build():.1f} s")
    lesson = next((copy / "notebooks").glob("*.ipynb"))
    nb = nbformat.read(lesson, as_version=4)
    prose = next(c for c in nb.cells if c.cell_type == "markdown")
    prose.source += "\n\nA prose-only edit."
    nbformat.write(nb, lesson)
    rebuild = timed_build()
    print(f"rebuild after a prose-only edit of {lesson.name}: {rebuild:.1f} s "
          f"({budget('rebuild after a prose-only edit', rebuild, 10, 's')})")
    pdf_build(copy)
    return folder, copy / "_build" / "html"


#: The PDF's budgets (issue 25): built in 5 min at most, 20 MB at most.
PDF_BUDGET_S, PDF_BUDGET_MB = 300, 20


def pdf_build(copy):
    """The PDF of the built copy (its notebooks already executed, as in make test)."""
    heading("PDF (make pdf)")
    command = [str(BIN / "jupyter-book"), "build", str(copy), "--builder", "pdflatex",
               "-W", "-n", "--keep-going"]
    started = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=BOOK_BUILD_ENV)
    seconds = time.perf_counter() - started
    pdf = copy / "_build" / "latex" / "dq8-course.pdf"
    pages = re.search(r"Pages:\s+(\d+)", subprocess.run(
        ["pdfinfo", str(pdf)], capture_output=True, text=True, check=True).stdout)[1]
    megabytes = pdf.stat().st_size / 1e6
    print(f"PDF built in {seconds:.1f} s ({budget('the PDF build', seconds, PDF_BUDGET_S, 's')}; "
          f"notebooks from the cache of the clean build), {megabytes:.2f} MB "
          f"({budget('the PDF size', megabytes, PDF_BUDGET_MB, 'MB')}), {pages} pages")


# After MathJax has typeset a long page, Chromium lays it out and paints it:
# on the lesson its animation frames come a few a second for about a second.
# The frame rates below are the steady state, measured once every replay
# has drawn and the page's frames come at 20 a second or more for 0.5 s;
# how long that took after MathJax is printed with the page.
_SETTLE_JS = """async () => {
  const t0 = performance.now();
  const replays = () => [...document.querySelectorAll('div.dq8-replay')];
  while (performance.now() - t0 < 20000) {
    let frames = 0, counting = true;
    const count = () => { frames++; if (counting) requestAnimationFrame(count); };
    requestAnimationFrame(count);
    await new Promise(resolve => setTimeout(resolve, 500));
    counting = false;
    const drawn = replays().every(div => div.dq8Player && div.dq8Player.rendered > 0);
    if (drawn && frames >= 10) return (performance.now() - t0) / 1000 - 0.5;
  }
  return null;
}"""

# Play each replay for 2 s and count the frames drawn, and in the same
# seconds the page's own animation frames: the 40 ms slots they fall in are
# the most frames any player could show (book/performance.md). Then time 30
# draws, and for a sweep 2 x runs switches of its parameter.
_FRAME_RATE_JS = """async () => {
  const results = [];
  for (const p of window.DQ8Replay ? DQ8Replay.players : []) {
    p.root.scrollIntoView();
    await new Promise(resolve => setTimeout(resolve, 300));   // the scroll is drawn
    p.setFrame(0);
    const ticks = [];
    let counting = true;
    const count = (time) => { ticks.push(time); if (counting) requestAnimationFrame(count); };
    requestAnimationFrame(count);
    const before = p.rendered, started = performance.now();
    p.play();
    await new Promise(resolve => setTimeout(resolve, 2000));
    p.pause();
    counting = false;
    const seconds = (performance.now() - started) / 1000, drawn = p.rendered - before;
    const slots = new Set(ticks.map(t => Math.floor((t - ticks[0]) / p.data.interval_ms))).size;
    const gl = p.renderer.getContext(), t = performance.now();
    for (let i = 0; i < 30; i++) { p.setFrame(i % p.frames); p.render(); gl.finish(); }
    const draw = (performance.now() - t) / 30, switches = [];
    if (p.runSlider) {
      for (let i = 0; i < 2 * p.runs.length; i++) {
        const t0 = performance.now();
        p.runSlider.value = String((p.run + 1) % p.runs.length);
        p.runSlider.dispatchEvent(new Event('input'));
        gl.finish();
        switches.push(performance.now() - t0);
      }
    }
    results.push({drawn: drawn / seconds, slots: slots / seconds, draw, switches,
                  width: p.canvas.width, height: p.canvas.height, due: 1000 / p.data.interval_ms});
  }
  return results;
}"""

# The baseline: a page that only redraws a WebGL canvas (the player's size,
# no antialiasing, its drawing buffer kept) once every 40 ms slot.
_BARE_CANVAS = """<!doctype html><body style="margin:0"><canvas width="W" height="H"></canvas><script>
const gl = document.querySelector('canvas').getContext('webgl2', {antialias: false, preserveDrawingBuffer: true});
window.measure = (ms) => new Promise(done => { let drawn = 0, slot = -1; const t0 = performance.now();
  const step = (now) => { const s = Math.floor(now / INTERVAL);
    if (s !== slot) { slot = s; gl.clearColor((s % 25) / 25, 0.5, 0.5, 1); gl.clear(gl.COLOR_BUFFER_BIT); drawn++; }
    if (now - t0 < ms) requestAnimationFrame(step); else done(drawn / ((performance.now() - t0) / 1000)); };
  requestAnimationFrame(step); });
</script>"""


def bare_canvas_rate(browser, width, height, interval_ms):
    page = browser.new_page()
    page.set_content(_BARE_CANVAS.replace("W", str(width)).replace("H", str(height))
                     .replace("INTERVAL", f"{interval_ms:g}"))
    rate = page.evaluate("measure(2000)")
    page.close()
    return rate


def page_weights(html_root):
    from playwright.sync_api import sync_playwright
    sys.path.insert(0, str(ROOT / "tests"))
    from book_pages import CHROMIUM, CHROMIUM_ARGS, START_EVERY_REPLAY, served, toc_pages

    heading("pages: the HTML and everything it loads (Chromium)")
    heaviest = (0, "")
    with served(html_root) as site, sync_playwright() as p:
        base = site + "/"
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for name in toc_pages():
            # A context of its own: nothing from another page's cache, the
            # page's whole weight.
            context = browser.new_context()
            page = context.new_page()
            loaded = {}
            page.route(re.compile(r"^(?!" + re.escape(base) + ")"), lambda route: route.abort())

            def record(response, loaded=loaded):
                try:
                    loaded[response.url] = (response.request.resource_type, len(response.body()))
                except Exception:      # aborted or redirected: nothing was loaded
                    pass

            page.on("response", record)
            page.goto(base + name + ".html", wait_until="networkidle")
            page.evaluate("() => window.MathJax && MathJax.startup && MathJax.startup.promise")
            page.wait_for_load_state("networkidle")
            by_kind = {}
            for kind, size in loaded.values():
                by_kind[kind] = by_kind.get(kind, 0) + size
            total = sum(by_kind.values())
            kinds = ", ".join(f"{k} {v / 1e6:.2f}" for k, v in sorted(by_kind.items()))
            print(f"{name}.html: {total / 1e6:.2f} MB in {len(loaded)} files ({kinds} MB)")
            heaviest = max(heaviest, (total, name))
            replays = page.evaluate("document.querySelectorAll('div.dq8-replay').length")
            if replays:
                # A replay starts when it comes near the view (replay.js): every
                # one is started here, to be measured (as the tests do).
                page.evaluate(START_EVERY_REPLAY)
                settled = page.evaluate(_SETTLE_JS)
                print("  the page settled " + (f"{settled:.1f} s after MathJax" if settled is not None
                                               else "not within 20 s") + " (see above)")
            rates = page.evaluate(_FRAME_RATE_JS)
            if len(rates) != replays:
                # Never a silent gap: a replay not measured counts as over its budget.
                budget(f"{name}.html: replays measured ({len(rates)} of {replays})",
                       replays - len(rates), 0, "missing")
            for k, r in enumerate(rates):
                bare = bare_canvas_rate(browser, r["width"], r["height"], 1000 / r["due"])
                load = Path("/proc/loadavg").read_text().split()[0]
                print(f"  replay {k + 1}: drew {r['drawn']:.1f} of the {r['due']:g} frames due a "
                      f"second; in the same seconds the page's animation frames fell in "
                      f"{r['slots']:.1f} of {r['due']:g} slots, and a bare WebGL canvas page drew "
                      f"{bare:.1f} (load average {load}); {r['draw']:.1f} ms to draw a frame "
                      f"(SwiftShader)")
                if r["switches"]:
                    times = sorted(r["switches"])
                    median = times[len(times) // 2]
                    limit = budget(f"{name}, replay {k + 1}: a switch of the parameter (median)",
                                   median, 50, "ms")
                    print(f"    switching the parameter redraws in {median:.1f} ms "
                          f"(median of {len(times)}; largest {times[-1]:.1f} ms; {limit})")
            context.close()
        browser.close()
    limit = budget(f"heaviest page, {heaviest[1]}.html", heaviest[0] / 1e6, 4, "MB")
    print(f"heaviest page: {heaviest[1]}.html, {heaviest[0] / 1e6:.2f} MB with all it loads "
          f"({limit})")


def tree_rss(pid):
    """Resident memory of ``pid`` and all its descendants [bytes]."""
    children, rss = {}, {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
                children.setdefault(int(fields[1]), []).append(int(entry.name))
                rss[int(entry.name)] = int(fields[21]) * 4096
            except (OSError, IndexError, ValueError):
                pass
    total, todo = 0, [pid]
    while todo:
        current = todo.pop()
        total += rss.get(current, 0)
        todo += children.get(current, [])
    return total


def timed_grading(arguments):
    """Run the grader's command line; (seconds, peak memory of its process tree)."""
    start, peak = time.monotonic(), 0
    process = subprocess.Popen([str(BIN / "python"), "-m", "robots.homework.grade",
                                *arguments], cwd=ROOT, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    while process.poll() is None:
        peak = max(peak, tree_rss(process.pid))
        time.sleep(0.5)
    if process.returncode != 0:
        sys.exit(f"the grader failed: {process.stderr.read()[-2000:]}")
    return time.monotonic() - start, peak


def grading(students=30, jobs=2):
    """One grading of the reference, then a class of ``students`` with --jobs."""
    sys.path.insert(0, str(ROOT / "tests" / "homework"))
    from submission_kit import reference

    from robots.homework import sandbox

    isolation = sandbox.detect()
    heading(f"grading (isolation: {isolation.mode})")
    with tempfile.TemporaryDirectory(prefix="dq8-bench-grading-") as scratch:
        scratch = Path(scratch)
        reference(scratch / "one")
        seconds, peak = timed_grading([str(scratch / "one"), "--out", str(scratch / "out1")])
        print(f"one reference grading: {seconds:.1f} s, process tree at most "
              f"{peak / 1e6:.0f} MB")
        for number in range(students):
            shutil.copytree(scratch / "one", scratch / "class" / f"student{number:02d}")
        seconds, peak = timed_grading(["--each", str(scratch / "class"), "--jobs", str(jobs),
                                       "--out", str(scratch / "out")])
        print(f"a class of {students} (the reference each) with --jobs {jobs}: "
              f"{seconds:.0f} s, {seconds / students:.1f} s a student, process tree at "
              f"most {peak / 1e6:.0f} MB")


# Recorded from the start of the document: long tasks (50 ms or more), the
# first paint, and (once painted) a scroll to the first replay, then when
# it has drawn a frame and Play has started it.
_LOAD_INIT = """
window.dq8Load = {tasks: [], paint: null, ready: null, scrolled: null, drifted: 0};
new PerformanceObserver((list) => { for (const e of list.getEntries())
  dq8Load.tasks.push([e.startTime, e.duration]); }).observe({type: 'longtask', buffered: true});
new PerformanceObserver((list) => {
  for (const e of list.getEntries()) {
    if (e.name !== 'first-contentful-paint' || dq8Load.paint !== null) continue;
    dq8Load.paint = e.startTime;
    const poll = () => {
      const first = document.querySelector('div.dq8-replay');
      if (first && dq8Load.scrolled === null) {      // parsed: the reader scrolls to it
        first.scrollIntoView({block: 'center'});
        dq8Load.scrolled = performance.now();
        // ... and back to it if the page moves it out of view while it
        // loads (the sections above it take their real heights as they are
        // laid out: once in about 40 loads here, the replay ended 5000 px
        // below the view, and never started). An observer: no layout read.
        new IntersectionObserver((entries, observer) => {
          if (dq8Load.ready !== null) { observer.disconnect(); return; }
          if (entries.every((entry) => entry.isIntersecting)) return;
          dq8Load.drifted += 1;
          first.scrollIntoView({block: 'center'});
        }).observe(first);
      }
      const player = first && first.dq8Player;
      if (player && player.rendered > 0) {
        player.play();
        if (player.playing) { dq8Load.ready = performance.now(); player.pause(); return; }
      }
      if (document.readyState !== 'loading' && !first) return;   // a page without replays
      setTimeout(poll, 20);
    };
    poll();
  }
}).observe({type: 'paint', buffered: true});
"""
PLAIN_PAGE = "book/running"      # prose only: what the machine gives any page in this run


def load_figures(html_root):
    """The load budgets: first replay interactive, longest task, long tasks."""
    from playwright.sync_api import sync_playwright
    sys.path.insert(0, str(ROOT / "tests"))
    from book_pages import CHROMIUM, CHROMIUM_ARGS, READING_LAPTOP, served, toc_pages

    heading("loading: first replay interactive (budget 3 s), main-thread long tasks "
            "(budget: none over 200 ms), beside a plain page")
    pages = [name for name in toc_pages()
             if 'class="dq8-replay"' in (Path(html_root) / f"{name}.html").read_text(errors="replace")]
    with served(html_root) as site, sync_playwright() as p:
        base = site + "/"
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for name in [PLAIN_PAGE, *pages]:
            context = browser.new_context(viewport=READING_LAPTOP)
            context.add_init_script(_LOAD_INIT)
            page = context.new_page()
            page.route(re.compile(r"^(?!" + re.escape(base) + ")"), lambda route: route.abort())
            page.goto(base + name + ".html", wait_until="load", timeout=120_000)
            has_replay = page.evaluate("document.querySelector('div.dq8-replay') !== null")
            if has_replay:
                page.wait_for_function("() => dq8Load.ready !== null", timeout=120_000)
            page.wait_for_function("() => performance.getEntriesByType('navigation')[0].loadEventEnd > 0",
                                   timeout=120_000)
            # Interactive: drawn and playing, then 2 s with no long task (as
            # Lighthouse's time to interactive, with a shorter quiet window).
            interactive = page.evaluate("""async () => {
              let t = dq8Load.ready || performance.getEntriesByType('navigation')[0].loadEventEnd;
              while (performance.now() < t + 2000 || performance.now() < 4000) {
                await new Promise(resolve => setTimeout(resolve, 250));
                for (const [start, duration] of dq8Load.tasks) if (start < t + 2000) t = Math.max(t, start + duration);
              }
              return t;
            }""")
            r = page.evaluate("""() => ({...dq8Load, load: performance.getEntriesByType('navigation')[0].loadEventEnd})""")
            tasks = [d for start, d in r["tasks"] if start < interactive]
            load = Path("/proc/loadavg").read_text().split()[0]
            first = ""
            if has_replay:
                budget(f"{name}.html: first replay interactive", interactive / 1000, 3.0, "s")
                first = f"first replay interactive at {interactive / 1000:.1f} s, "
                if r["drifted"]:
                    first += f"(scrolled back to it {r['drifted']} times), "
            budget(f"{name}.html: longest main-thread task while loading",
                   max(tasks, default=0), 200, "ms")
            print(f"{name}.html: first paint {r['paint'] / 1000:.1f} s, {first}"
                  f"load event {r['load'] / 1000:.1f} s; long tasks until then: "
                  f"longest {max(tasks, default=0):.0f} ms, {sum(tasks) / 1000:.1f} s in all "
                  f"({len(tasks)}) (load average {load})")
            context.close()
        browser.close()


def main():
    if sys.argv[1:] == ["grading"]:
        return grading()
    if sys.argv[1:] == ["checks"]:
        return exercise_checks()
    if sys.argv[1:2] == ["load"]:
        load_figures(Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "_build" / "html")
        report_budgets()
        return
    check = "--check" in sys.argv[1:]
    replay_library()
    exercise_checks()
    grading()
    heading("notebooks")
    for path in sorted((ROOT / "notebooks").rglob("*.ipynb")):
        if ".ipynb_checkpoints" not in path.parts:
            execute(path)
    folder, html_root = build_twice()
    try:
        page_weights(html_root)
        load_figures(html_root)
    finally:
        shutil.rmtree(folder)
    over = report_budgets()
    if check and over:
        sys.exit(f"over budget: {'; '.join(over)} (make bench-check: run it on a quiet "
                 f"machine, book/performance.md)")


if __name__ == "__main__":
    main()
