# GitHub Actions: the validation matrix as a CI matrix, one job per shard, then a merge job.
# The merge job's exit status is the verdict: it fails when a criterion of the spec fails
# (the failing runs are in its log and in the summary artifact).
name: validate

on:
  workflow_dispatch:
  schedule:
    - cron: "0 3 * * 1"   # weekly

env:
  SHARDS: 4
  SPEC: validation/default.toml
  CARGO_TERM_COLOR: never

jobs:
  shard:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3, 4]   # keep in step with SHARDS
    steps:
      - uses: actions/checkout@v4
      - run: cargo build --release --locked -p xtask   # rust-toolchain.toml pins the toolchain
      # CI=true hides the progress bar; all cores of the runner are used.
      - run: target/release/xtask validate "$SPEC" --shard "${{ matrix.shard }}/$SHARDS" --out "shard-${{ matrix.shard }}"
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.shard }}
          path: shard-${{ matrix.shard }}

  merge:
    needs: shard
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/download-artifact@v4
        with:
          pattern: shard-*
          path: shards
      - run: cargo build --release --locked -p xtask
      - run: target/release/xtask validate merge shards/shard-* --out results/validate
      - if: always()
        uses: actions/upload-artifact@v4
        with:
          name: validate-summary
          path: results/validate
