# Weekly (and on demand): every external link of the built book checked with
# Sphinx's linkcheck builder. A workflow of its own, so a dead link elsewhere
# is reported here and never fails the main build (ci.yml).
name: Link check

on:
  schedule:
    - cron: "41 5 * * 1"   # Mondays, 05:41 UTC
  workflow_dispatch:

permissions: {}

concurrency:
  group: linkcheck-${{ github.ref }}
  cancel-in-progress: true

jobs:
  linkcheck:
    name: external links
    runs-on: ubuntu-24.04
    timeout-minutes: 60
    container:
      image: python:3.11-bookworm@sha256:b99029c95d3d37fb1e4e76d287f7984373dca77c665885986e31b2c95260c13c
    permissions:
      contents: read
    steps:
      - uses: actions/checkout@3d3c42e5aac5ba805825da76410c181273ba90b1 # v7.0.1
        with:
          persist-credentials: false
      - name: Cache pip's downloads
        uses: actions/cache@27d5ce7f107fe9357f9df03efb73ab90386fccae # v5.0.5
        with:
          path: ~/.cache/pip
          key: pip-${{ hashFiles('requirements.txt', 'pyproject.toml') }}
      - name: Set up the course's environment
        run: make setup
      - name: Check the external links
        run: .venv/bin/jupyter-book build . --builder linkcheck
      - name: Check the PDF's external links
        run: |
          bash .ci/install-tex
          make pdf
          .venv/bin/python .ci/pdf_links.py | tee -a _build/linkcheck/output.txt
      - name: Report the links that are not fine
        if: ${{ !cancelled() }}
        run: |
          {
            echo "## Link check"
            echo
            if [ -s _build/linkcheck/output.txt ]; then
              echo '```'
              cat _build/linkcheck/output.txt
              echo '```'
            else
              echo "Every external link answered."
            fi
          } >> "$GITHUB_STEP_SUMMARY"
