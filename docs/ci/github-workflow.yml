# docs/ci/github-workflow.yml — .github/workflows/hil.yml of a firmware repository: the app at
# its root (as idf-host/examples/robotat-idf-app), its scenarios in hil/scenarios/. Three
# shards of a 20-seed sweep, each checked for determinism, then one merged result.
name: hil
on:
  push:
  pull_request:
jobs:
  hil:
    runs-on: ubuntu-24.04
    strategy:
      fail-fast: false
      matrix:
        shard: ["1/3", "2/3", "3/3"]
    steps:
      - uses: actions/checkout@v5
      # the rig: replace robotat-lab/hil-rig with where the rig's repository lives
      - uses: robotat-lab/hil-rig@main
        with:
          scenario: hil/scenarios
          firmware: "idf:."
          shard: ${{ matrix.shard }}
          seeds: "1..20"
          args: --jobs 2 --check-determinism
  merge:
    needs: hil
    if: always()
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v5
        with:
          repository: robotat-lab/hil-rig
          path: rig
      - name: Build hil-runner
        run: cargo build --release -p hil-runner --manifest-path rig/Cargo.toml
      - uses: actions/download-artifact@v7
        with:
          pattern: hil-runs-*
          path: shards
      - name: Merge the shards
        run: rig/target/release/hil-runner merge merged shards/*/hil-runs
      - uses: actions/upload-artifact@v6
        if: always()
        with:
          name: hil-merged
          path: merged
