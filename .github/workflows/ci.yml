# Runs exactly what CI runs on a clean clone (.ci/run: lint, tests, notebooks, then the installed
# wheel's smoke test), on the oldest supported and the newest Python.
name: ci
on:
  push:
  pull_request:
jobs:
  test:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        python-version: ["3.10", "3.13"]
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: ${{ matrix.python-version }}
      - name: C compiler for CasADi code generation
        run: sudo apt-get update && sudo apt-get install -y gcc
      - name: .ci/run
        run: bash .ci/run
