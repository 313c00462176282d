# The course's commands. `make book` and `make test` each do the whole set-up
# first (a virtual environment in .venv with requirements.txt), so on a new
# machine they are the only two commands you need.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# What the set-up installs; the upgrade canary (make test-latest) passes its
# unpinned copy instead.
REQUIREMENTS ?= requirements.txt
HTML := _build/html
# JupyterLab and Notebook 7 as the course ships them: no news and no update
# check (both would fetch from the internet, and the news prompt covers the
# page), and the theme that follows the browser's colour scheme (light or
# dark; a reader who picks a theme in the menu turns this off).
LAB_SETTINGS := {"@jupyterlab/apputils-extension:notification": {"fetchNews": "false", "checkForUpdates": false}, "@jupyterlab/apputils-extension:themes": {"adaptive-theme": true}}
LAB_OVERRIDES := $(VENV)/share/jupyter/lab/settings/overrides.json
# The course's kernel shows figures as their cells lay them out (constrained
# layout, or margins set in the cell) instead of cropping each to its ink,
# which draws every figure twice: about 0.45 s of the lesson's 5 s budget
# (book/performance.md). Elsewhere (Colab) figures are cropped, as usual.
KERNEL_CONFIG := $(VENV)/etc/ipython/ipython_kernel_config.py
KERNEL_SETTINGS := c.InlineBackend.print_figure_kwargs = {"bbox_inches": None}
# In the book's build (DQ8_PRINT_FIGURES, set below) each figure is also kept
# as a vector PDF, which the PDF prints (the HTML pages show the PNG); the
# notebooks, nbval and the bench draw PNG only, once.
PRINT_FIGURES := import os; c.InlineBackend.figure_formats = {"png", "pdf"} if os.environ.get("DQ8_PRINT_FIGURES") else {"png"}
# Kernels come from this environment, whatever else the machine has.
export JUPYTER_PATH := $(abspath $(VENV))/share/jupyter

.PHONY: setup book pdf test test-under-load test-latest repository lab notebook serve outputs bench bench-check starter grade autograder viewer clean

setup: $(STAMP) $(LAB_OVERRIDES) $(KERNEL_CONFIG)

$(STAMP): $(REQUIREMENTS) pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r $(REQUIREMENTS)
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (DQ8 course)"
	touch $@

$(LAB_OVERRIDES): Makefile | $(STAMP)
	mkdir -p $(dir $@)
	echo '$(LAB_SETTINGS)' > $@

$(KERNEL_CONFIG): Makefile | $(STAMP)
	mkdir -p $(dir $@)
	echo '$(KERNEL_SETTINGS)' > $@
	echo '$(PRINT_FIGURES)' >> $@

# jupyter-cache keys a notebook on its own code cells only, and Sphinx re-reads
# only changed files: when the code the notebooks import (or the kernel's
# settings) changes, drop both the execution cache and Sphinx's environment,
# so every notebook runs again.
IMPORTED_CODE := $(wildcard robots/*.py robots/*/*.py robots/viewer/*.js notebooks/*/*.py)
CODE_STAMP := _build/.imported-code

$(CODE_STAMP): $(IMPORTED_CODE) $(KERNEL_CONFIG)
	rm -rf _build/.jupyter_cache _build/.doctrees
	mkdir -p _build && touch $@

## book: build the HTML book into _build/html (executes the notebooks, cached)
book: $(STAMP) $(KERNEL_CONFIG) $(CODE_STAMP)
	DQ8_PRINT_FIGURES=1 $(BIN)/jupyter-book build . -W -n --keep-going
	@echo "The book is at $(abspath $(HTML))/index.html (or run: make serve)"

## test: build the book and its PDF, then run every test (nbval, pytest, browser)
PYTEST := $(BIN)/python -m pytest -n 2 --dist loadfile
test: book pdf $(LAB_OVERRIDES)
	bash .ci/install-chromium
	bash .ci/install-bubblewrap
	$(PYTEST)

## test-under-load: every test, as make test, beside a CPU hog on every core
## (Debian's stress-ng), stopped when the tests end: no test may depend on a
## quiet machine (issue 27)
test-under-load: book pdf $(LAB_OVERRIDES)
	bash .ci/install-chromium
	bash .ci/install-bubblewrap
	bash .ci/install-stress-ng
	stress-ng --cpu $$(nproc) --quiet & hog=$$!; \
	trap 'kill $$hog; wait $$hog 2>/dev/null' EXIT; \
	$(PYTEST)

## test-latest: the upgrade canary: build and test against the newest releases
## (pins removed) in a separate copy, .latest/ (its own venv and _build)
test-latest:
	$(PYTHON) .ci/test_latest.py

## repository: after changing repository.url in _config.yml (a fork), rewrite
## every copy of it (install cells, links) to the new value
repository: $(STAMP)
	$(BIN)/python .ci/repository_url.py --write

## lab: JupyterLab on the reader copies of the notebooks (in lab/), with the
## course's kernel; a copy you changed is kept (delete it for a fresh one)
LAB_DIR ?= lab
lab: setup
	$(BIN)/python book/_ext/reader_copies.py $(LAB_DIR)
	$(BIN)/jupyter lab $(LAB_DIR)

## notebook: the same reader copies in Jupyter Notebook 7
notebook: setup
	$(BIN)/python book/_ext/reader_copies.py $(LAB_DIR)
	$(BIN)/jupyter notebook $(LAB_DIR)

## serve: serve the built book on http://127.0.0.1:8000
serve:
	$(BIN)/python -m http.server 8000 --bind 127.0.0.1 --directory $(HTML)

## outputs NB=notebooks/x.ipynb: re-execute a notebook and commit-ready strip it
outputs: setup
	$(BIN)/python .ci/refresh_outputs.py $(or $(NB),$(wildcard notebooks/*.ipynb notebooks/*/*.ipynb))

## bench: print execution, animation, page-size and build-time figures, and
## every budget against its limit
bench: setup
	$(BIN)/python .ci/bench.py

## bench-check: make bench, failing if a budget is over its limit; for a quiet
## machine (the Performance page's figures), never for CI
bench-check: setup
	$(BIN)/python .ci/bench.py --check

## starter: the homework's starter files, generated from the reference solution, in _build/starter
starter: $(STAMP)
	$(BIN)/python -m robots.homework.starter _build/starter

## grade SUBMISSION=folder-or-zip | CLASS=folder (one subfolder or zip per student)
##   [OUT=dir] [JOBS=n]: each submission runs in a sandbox (Debian's bubblewrap)
grade: $(STAMP)
	@if [ -z "$(SUBMISSION)$(CLASS)" ]; then \
	  echo "usage: make grade SUBMISSION=folder-or-zip   (one student)"; \
	  echo "       make grade CLASS=folder               (one subfolder or zip per student)"; \
	  exit 2; fi
	$(BIN)/python -m robots.homework.grade $(if $(CLASS),--each "$(CLASS)","$(SUBMISSION)") $(if $(OUT),--out "$(OUT)") $(if $(JOBS),--jobs $(JOBS))

## autograder: the Gradescope autograder (setup.sh, run_autograder, the grader
## without the reference solution) in _build/autograder/autograder.zip
autograder: $(STAMP)
	$(BIN)/python -m robots.homework.autograder build _build/autograder

## pdf: the book as one PDF, _build/pdf/dq8-course.pdf (XeLaTeX with Debian's
## TeX Live, installed by .ci/install-tex when root): every replay as a strip
## of keyframes, the solutions at each chapter's end
PDF := _build/pdf/dq8-course.pdf
pdf: $(STAMP) $(KERNEL_CONFIG) $(CODE_STAMP)
	bash .ci/install-tex
	DQ8_PRINT_FIGURES=1 $(BIN)/jupyter-book build . --builder pdflatex -W -n --keep-going
	mkdir -p $(dir $(PDF))
	cp _build/latex/dq8-course.pdf $(PDF)
	@# Served beside the book, where its download menu links it.
	if [ -d $(HTML) ]; then cp $(PDF) $(HTML)/dq8-course.pdf; fi
	@echo "The PDF is at $(abspath $(PDF))"

## viewer: rebuild robots/viewer/three-bundle.min.js from three.js on npm (needs npm)
viewer:
	bash robots/viewer/build-three.sh

clean:
	rm -rf _build .latest
