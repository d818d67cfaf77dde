# Example: gate a solver's accuracy and iteration counts in GitHub Actions.
#
# Copy to .github/workflows/solver-regression.yml in your repository. It runs a case,
# compares the run with the baseline committed under reports/baselines/, writes the
# Markdown summary to the job's summary page (compare appends to $GITHUB_STEP_SUMMARY
# by itself) and uploads the run folder and the JUnit XML.
#
# Make or refresh the baseline deliberately, on your machine, and commit it:
#   python -m benchharness run cases/smoke.toml --out reports/smoke-local
#   python -m benchharness baseline reports/smoke-local --out reports/baselines/smoke.csv
# or accept a run's differences: compare reports/baselines/smoke.csv RUN --update
#
# compare exits 0 (no regression), 1 (regression: the job fails) or 2 (bad input).
name: solver regression gate

on:
  push:
    branches: [main]
  pull_request:

jobs:
  gate:
    runs-on: ubuntu-latest
    timeout-minutes: 30
    env:
      CASE: smoke            # cases/$CASE.toml, baseline reports/baselines/$CASE.csv
      RUN_DIR: reports/ci-run
    steps:
      - uses: actions/checkout@v4

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip

      - name: Install
        run: python -m pip install -e .   # your project, with benchharness as a dependency

      - name: Run the case
        run: python -m benchharness run "cases/$CASE.toml" --out "$RUN_DIR"

      - name: Compare with the committed baseline
        run: >
          python -m benchharness compare "reports/baselines/$CASE.csv" "$RUN_DIR"
          --junit "$RUN_DIR/compare.xml"

      # Optional: show each cell as a test in the checks tab (any JUnit reporter works).
      - name: Publish the JUnit report
        if: ${{ !cancelled() && hashFiles(format('{0}/compare.xml', env.RUN_DIR)) != '' }}
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: ${{ env.RUN_DIR }}/compare.xml
          check_name: solver regression gate

      - name: Keep the run folder
        if: ${{ !cancelled() }}
        uses: actions/upload-artifact@v4
        with:
          name: benchharness-${{ env.CASE }}-run
          path: ${{ env.RUN_DIR }}
          if-no-files-found: ignore
