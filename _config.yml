# Jupyter Book 1.x configuration. Build with: make book
title: "Optimization-based robot control with DQ Robotics"
author: "The DQ8 executable book contributors"
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [.venv, _build, .latest, lab, README.md, tests, robots, .ci, .pytest_cache, "**/.ipynb_checkpoints"]

execute:
  # Executed through jupyter-cache: a prose-only edit does not re-run a notebook.
  execute_notebooks: cache
  timeout: 300          # per cell, in seconds
  allow_errors: false
  run_in_temp: false    # each notebook runs in its own folder, as nbval runs it

parse:
  # This list replaces Jupyter Book's defaults: name every extension used.
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - html_image
    - substitution

# The PDF (make pdf): XeLaTeX, for the Unicode of the prose (η, λ, ≥).
latex:
  latex_engine: xelatex
  use_jupyterbook_latex: true
  latex_documents:
    targetname: dq8-course.tex

bibtex_bibfiles:
  - book/references.bib

# The repository, in one place: launch, repository and issue buttons use it.
repository:
  url: https://github.com/dq8-course/dq8-executable-book
  path_to_book: ""
  branch: main

# Colab opens the reader copy, from the branch CI publishes (book/_ext/reader_copies.py).
launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: https://mybinder.org
  colab_url: https://colab.research.google.com

html:
  use_repository_button: true
  use_issues_button: true
  use_edit_page_button: false
  use_download_button: true   # .ipynb (the reader copy, book/_ext/reader_copies.py) and .md of each page
  home_page_in_navbar: true
  favicon: book/_static/favicon.svg

sphinx:
  # Merge config below into what Jupyter Book derives (html_theme_options
  # holds the repository and launch buttons) instead of replacing it.
  recursive_update: true
  extra_extensions:
    - sphinx_exercise     # the lesson's {exercise} and {solution} directives
  local_extensions:
    offline_mathjax: book/_ext
    page_scripts: book/_ext
    starter_files: book/_ext
    replay_assets: book/_ext
    accessibility: book/_ext
    # Each replay as a strip of keyframes: in the PDF, in print, without WebGL.
    keyframes: book/_ext
    # The PDF's own layout: the solutions at each chapter's end.
    pdf_book: book/_ext
    # The download button's .ipynb and the Colab button: the reader copies.
    reader_copies: book/_ext
  config:
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    nb_merge_streams: true
    # The PDF takes a replay's HTML, which book/_ext/keyframes.py turns into
    # its strip of keyframes (LaTeX would otherwise drop it without a trace).
    nb_mime_priority_overrides: [["latex", "text/html", 5]]
    # bbm, which Jupyter Book's LaTeX class loads, as a stand-in (book/_latex/bbm.sty).
    latex_additional_files: [book/_latex/bbm.sty]
    latex_elements:
      # The notebooks number their own sections ("3. Quadratic optimization"):
      # LaTeX numbers the chapters only, so no section reads "1.4 3. ...".
      preamble: \setcounter{secnumdepth}{0}
      # Chapters start on the next page, not the next right-hand one: no
      # blank pages in a PDF read on a screen or printed two-sided.
      extraclassoptions: openany
    # Citations in the text as the reader copies write them: (Marinho et al.,
    # 2019, Eq. 3), in round brackets (book/_ext/reader_copies.py defines it).
    bibtex_reference_style: dq8_author_year_round
    # The reference lists labelled as the text cites ("Marinho et al., 2019")
    # and sorted by author and year: the style that book/_ext/reader_copies.py
    # defines and the reader copies use too.
    bibtex_default_style: dq8_author_year
    # Each notebook lists the works it cites at its end, and the landing page
    # lists them all: a work is then in two lists, which is the point. A cite
    # lands on its own page's list (sphinxcontrib-bibtex resolves on the same
    # page first).
    suppress_warnings: [bibtex.duplicate_citation]
    html_show_sourcelink: false
    # The weekly link check (linkcheck.yml): `make serve`'s local address is
    # not a link to check.
    linkcheck_ignore: ['^http://127\.0\.0\.1']
    html_static_path: [book/_static]
    html_css_files: [dq8.css, dq8-keyframes.css]
    # dq8-folds.js: a fold opens from anywhere on its title bar; dq8-tables.js:
    # a table wider than the column becomes one card per row; dq8-search.js:
    # search results that read, and land on their section; dq8-pdf.js: the
    # book's PDF in the download menu.
    html_js_files: [dq8.js, dq8-folds.js, dq8-tables.js, dq8-search.js, dq8-pdf.js]
    # The reader's colour mode (the theme's switcher, else the system's).
    # Left unset, the mode is empty and pydata-sphinx-theme logs
    # "Got invalid theme mode" in the console of every page.
    html_context:
      default_mode: auto
    html_theme_options:
      # pydata-sphinx-theme 0.17 fills an unset navbar_persistent with a
      # search field, so sphinx-book-theme 1.3 shows an empty header band
      # holding a second search field (executablebooks/sphinx-book-theme#986).
      # Empty, the band is gone; the sidebar keeps the one search field.
      navbar_persistent: []
