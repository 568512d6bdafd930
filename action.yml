# hil-runner as a GitHub Action: installs the rig from this action's own checkout, runs
# scenarios against a firmware (one shard of them, a seed sweep), writes JUnit, and uploads the
# run directories as an artefact whatever the outcome. docs/ci.md shows whole workflows.
name: hil-runner
description: >-
  Runs hil-runner scenarios (a file or a directory) against a firmware on the rig's fakes of the
  Robotat and the 3pi+, writes JUnit and uploads the run directories.
inputs:
  scenario:
    description: >-
      A scenario TOML file or a directory of them, relative to the workspace; a path that is not
      there but is in the rig (fixtures/scenarios/route1.toml) is taken from the rig.
    required: true
  firmware:
    description: "reference | exec:CMD | idf:DIR (an ESP-IDF or PlatformIO app, relative to the workspace)"
    required: false
    default: reference
  shard:
    description: "I/N: this job's shard of the runs (empty: all of them)"
    required: false
    default: ""
  seeds:
    description: "A..B or S,S,...: a seed sweep, each scenario once per seed (empty: each scenario's own seed)"
    required: false
    default: ""
  junit:
    description: Where the JUnit XML goes, relative to the workspace
    required: false
    default: hil-junit.xml
  args:
    description: "More `hil-runner run` arguments, split on spaces (e.g. --jobs 2 --check-determinism)"
    required: false
    default: ""
  out:
    description: The runs' output directory (hil-runner run --out), uploaded as the artefact
    required: false
    default: hil-runs
  artifact:
    description: "The artefact's name (empty: hil-runs, or hil-runs-I-of-N for a shard)"
    required: false
    default: ""
outputs:
  exit-code:
    description: "hil-runner's exit code: 0 passed, 1 an assertion failed, 2 config error, 3 firmware crashed or hung"
    value: ${{ steps.run.outputs.exit-code }}
runs:
  using: composite
  steps:
    - name: Install the rig (scripts/setup, cargo build --release -p hil-runner)
      shell: bash
      env:
        HIL_RIG: ${{ github.action_path }}
      run: |
        "$HIL_RIG/scripts/setup"
        cargo build --release -p hil-runner --manifest-path "$HIL_RIG/Cargo.toml"
    - name: Run the scenarios
      id: run
      shell: bash
      env:
        HIL_RIG: ${{ github.action_path }}
        HIL_SCENARIO: ${{ inputs.scenario }}
        HIL_FIRMWARE: ${{ inputs.firmware }}
        HIL_SHARD: ${{ inputs.shard }}
        HIL_SEEDS: ${{ inputs.seeds }}
        HIL_JUNIT: ${{ inputs.junit }}
        HIL_ARGS: ${{ inputs.args }}
        HIL_OUT: ${{ inputs.out }}
        HIL_ARTIFACT: ${{ inputs.artifact }}
      run: |
        artifact="$HIL_ARTIFACT"
        if [ -z "$artifact" ]; then
          artifact=hil-runs
          [ -z "$HIL_SHARD" ] || artifact="hil-runs-${HIL_SHARD//\//-of-}"
        fi
        echo "artifact=$artifact" >> "$GITHUB_OUTPUT"
        scenario="$HIL_SCENARIO"
        if [ ! -e "$scenario" ] && [ -e "$HIL_RIG/$scenario" ]; then
          scenario="$HIL_RIG/$scenario"
        fi
        command=("$HIL_RIG/target/release/hil-runner" run "$scenario" --firmware "$HIL_FIRMWARE"
          --out "$HIL_OUT" --junit "$HIL_JUNIT")
        [ -z "$HIL_SHARD" ] || command+=(--shard "$HIL_SHARD")
        [ -z "$HIL_SEEDS" ] || command+=(--seeds "$HIL_SEEDS")
        read -r -a extra <<< "$HIL_ARGS"
        set +e
        "${command[@]}" "${extra[@]}"
        code=$?
        set -e
        echo "exit-code=$code" >> "$GITHUB_OUTPUT"
        exit "$code"
    - name: Upload the run directories
      if: always()
      uses: actions/upload-artifact@v6
      with:
        name: ${{ inputs.artifact || steps.run.outputs.artifact || 'hil-runs' }}
        path: |
          ${{ inputs.out }}
          ${{ inputs.junit }}
        if-no-files-found: warn
