# Example GitHub Actions workflow: render every scene headlessly and compare with goldens.
# Copy to .github/workflows/ggl-test.yml in your project.
#
# The runner has no GPU; Mesa's llvmpipe software renderer provides OpenGL through EGL.
# Make the goldens with the same renderer (llvmpipe) so they match byte for byte; the
# report warns when a golden was made by another GL implementation.
name: ggl golden tests

on:
  push:
  pull_request:

permissions:
  contents: read

jobs:
  golden:
    runs-on: ubuntu-24.04
    env:
      LIBGL_ALWAYS_SOFTWARE: "1"      # force llvmpipe even if a GPU driver were present
      GALLIUM_DRIVER: llvmpipe
    steps:
      - uses: actions/checkout@v4

      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
          cache: pip

      - name: Install Mesa (EGL + llvmpipe)
        run: |
          sudo apt-get update
          sudo apt-get install -y --no-install-recommends libegl1 libgl1 libgl1-mesa-dri libgles2

      - name: Install ggl
        run: |
          python -m pip install --upgrade pip
          python -m pip install .
          python -m pip install flip-evaluator   # optional: FLIP metric in the report

      - name: Golden-image tests
        run: ggl test scenes/ --goldens goldens/ --junit junit.xml --report report/
        # exit 1 = golden mismatch, 2 = bad scene/asset/option, 3 = no usable OpenGL.
        # ggl also appends a results table to the job summary ($GITHUB_STEP_SUMMARY).

      - name: Upload report
        if: ${{ !cancelled() }}            # above all when the tests failed
        uses: actions/upload-artifact@v4
        with:
          name: ggl-report
          path: |
            report/
            junit.xml
          if-no-files-found: warn
          retention-days: 14
