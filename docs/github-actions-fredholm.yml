# fredholm as a correctness gate in a renderer's repository, on GitHub Actions.
# Copy to .github/workflows/fredholm.yml and adjust the three marked lines. docs/ci.md explains each step.
name: fredholm

on:
  push:
  pull_request:

jobs:
  gate:
    runs-on: ubuntu-latest
    timeout-minutes: 30
    env:
      # where PoCL keeps compiled kernels: one directory, kept between runs by the cache step below
      FREDHOLM_CACHE_DIR: ${{ github.workspace }}/.fredholm-cache
      # what pip installs: fredholm's checkout below (or a wheel built from it, `pip wheel --no-deps ./fredholm -w
      # dist`, then "dist/fredholm-0.1.0-py3-none-any.whl"; or "-e ." inside fredholm's own repository)
      FREDHOLM_SPEC: "./fredholm"
    steps:
      - uses: actions/checkout@v4

      - name: Check out fredholm beside your code
        uses: actions/checkout@v4
        with:
          repository: your-org/fredholm   # ADJUST: where your copy of fredholm's repository is (owner/name)
          ref: v0.1.0                     # a tag or commit, so that the gate changes only when you move it
          path: fredholm

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip                      # pip's wheel cache, keyed by the files below
          cache-dependency-path: |
            pyproject.toml
            requirements*.txt

      - name: Restore the kernel cache
        uses: actions/cache@v4
        with:
          path: .fredholm-cache
          # PoCL names each binary by its source, options and device, so a restored older cache is never wrong,
          # only incomplete; the key changes with your dependency pins so that the cache does not grow forever
          key: fredholm-kernels-${{ runner.os }}-${{ hashFiles('pyproject.toml', 'requirements*.txt') }}
          restore-keys: fredholm-kernels-${{ runner.os }}-

      - name: Install fredholm (with PoCL, the CPU OpenCL driver)
        run: python -m pip install "$FREDHOLM_SPEC"

      - name: The gate on this machine (reference tracer, analytic cases, BRDF suite)
        # exit 0 pass, 1 a check failed, 2 bad input, 3 no OpenCL platform
        run: fredholm check --out reports/fredholm --junit reports/fredholm/junit.xml

      - name: Your renderer against fredholm's cases (pytest plugin)
        # ADJUST: your adapter (module:Class) and the cases your renderer supports; drop this step if none
        run: >-
          python -m pytest tests
          --fredholm-renderer my_renderer.fredholm_adapter:MyAdapter
          --fredholm-cases interior_sphere,convex_furnace,form_factors
          --junitxml reports/fredholm/pytest-junit.xml

      - name: Summary on the run's page
        if: always()
        run: test -f reports/fredholm/check.md && cat reports/fredholm/check.md >> "$GITHUB_STEP_SUMMARY" || true

      - name: Publish the report and the JUnit files
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: fredholm-report
          path: reports/fredholm/
          if-no-files-found: warn
