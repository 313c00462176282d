"""The course's benchmark: run with `make bench` (not a test: it prints).

1. One animation frame, profiled: dqrobotics-pyplot's artists + draw, against
   the course helper's update + blit + encode.
2. Each notebook executed in a fresh kernel from its own folder: total time,
   and for each animation its frames, interval, simulated duration, render
   time (the cell's run time) and embedded size.
3. The book built from a clean copy of the repository (notebooks executed),
   then rebuilt after a prose-only edit (a markdown cell changed).
4. Every page of the built copy opened in Chromium: bytes of the HTML and of
   everything it loads (scripts, styles, fonts, images), by kind.
"""
import re
import shutil
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt   # noqa: E402
import nbformat                   # noqa: E402
import numpy as np                # noqa: E402
from nbclient import NotebookClient  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
ANIMATION = re.compile(r'data-frames="(\d+)" data-interval-ms="([\d.]+)" data-duration-s="([\d.]+)"')


def heading(text):
    print(f"\n== {text}")


def profile_frame(repeats=10):
    from dqrobotics_extensions.pyplot import plot
    from robots import SevenDofPlanarRobotDH
    from robots.animation import animate_robot

    robot = SevenDofPlanarRobotDH.kinematics()
    q = np.full(7, 0.2)
    fig = plt.figure(figsize=(5, 5), dpi=72)
    ax = fig.add_subplot(projection="3d")
    build = draw = 0.0
    for _ in range(repeats):
        started = time.perf_counter()
        ax.cla()
        plot(robot, q=q, ax=ax)
        build += time.perf_counter() - started
        started = time.perf_counter()
        fig.canvas.draw()
        draw += time.perf_counter() - started
    plt.close(fig)
    heading("one frame (planar 7-DoF robot, 5x5 in at 72 dpi)")
    print(f"dqrobotics-pyplot, 3D axes: artists {1000 * build / repeats:.0f} ms"
          f" + draw {1000 * draw / repeats:.0f} ms per frame")
    times = 0.01 * np.arange(401)
    q_samples = np.outer(times, np.full(7, 0.1))
    animation = animate_robot(robot, times, q_samples, limits=((-1, 8), (-1, 8)),
                              figsize=(5, 5), dpi=72)
    print(f"course helper (update + blit + palette PNG): "
          f"{1000 * animation.render_seconds / animation.frame_count:.1f} ms per frame, "
          f"{animation.embedded_bytes / animation.frame_count / 1000:.1f} kB per frame")


def execute(path):
    nb = nbformat.read(path, as_version=4)
    started = time.perf_counter()
    NotebookClient(nb, timeout=600, kernel_name="python3", record_timing=True,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    total = time.perf_counter() - started
    print(f"{path.relative_to(ROOT)}: executed in {total:.1f} s (fresh kernel)")
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            html = output.get("data", {}).get("text/html", "")
            found = ANIMATION.search(html)
            if not found:
                continue
            frames, interval, duration = found.groups()
            timing = cell.metadata["execution"]
            render = (datetime.fromisoformat(timing["shell.execute_reply"].rstrip("Z"))
                      - datetime.fromisoformat(timing["iopub.execute_input"].rstrip("Z")))
            print(f"  animation: {frames} frames, {float(interval):g} ms apart, "
                  f"{float(duration):g} s simulated, rendered in "
                  f"{render.total_seconds():.2f} s, {len(html.encode()) / 1e6:.2f} MB embedded")


def build_twice():
    """Clean build of a copy, then a rebuild after a prose-only edit."""
    folder = Path(tempfile.mkdtemp(prefix="dq8-bench-"))
    copy = folder / "book"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns(".venv", "_build", ".git"))
    command = [str(BIN / "jupyter-book"), "build", str(copy), "-W", "-n", "--keep-going"]

    def timed_build():
        started = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - started

    heading("book build")
    print(f"clean build (executes every notebook): {timed_build():.1f} s")
    lesson = next((copy / "notebooks").glob("*.ipynb"))
    nb = nbformat.read(lesson, as_version=4)
    prose = next(c for c in nb.cells if c.cell_type == "markdown")
    prose.source += "\n\nA prose-only edit."
    nbformat.write(nb, lesson)
    print(f"rebuild after a prose-only edit of {lesson.name}: {timed_build():.1f} s")
    return folder, copy / "_build" / "html"


def page_weights(html_root):
    from playwright.sync_api import sync_playwright
    sys.path.insert(0, str(ROOT / "tests"))
    from book_pages import CHROMIUM, CHROMIUM_ARGS, served, toc_pages

    heading("pages: the HTML and everything it loads (Chromium)")
    with served(html_root) as site, sync_playwright() as p:
        base = site + "/"
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for name in toc_pages():
            page = browser.new_page()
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
            page.close()
        browser.close()


def main():
    profile_frame()
    heading("notebooks")
    for path in sorted((ROOT / "notebooks").rglob("*.ipynb")):
        if ".ipynb_checkpoints" not in path.parts:
            execute(path)
    folder, html_root = build_twice()
    try:
        page_weights(html_root)
    finally:
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()
