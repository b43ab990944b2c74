# GitHub Actions: the catalog as a 4-way matrix, then one merge job.
# Copy to .github/workflows/mechlab.yml. Each shard runs `mechlab check`
# (no frames, no GPU needed) on its slice; the merge job builds one
# results.json, JUnit file and report.md, and fails if a check failed.
name: mechlab
on: [push, pull_request]

jobs:
  shard:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3, 4]
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - run: cargo build --release
      # Exit 1 (a check failed) is a result the merge job reports; exit 2
      # (an error) fails this job too. The shard's results.json has both.
      - run: ./target/release/mechlab check --shard ${{ matrix.shard }}/4 --out out/shard-${{ matrix.shard }} || test $? -le 1
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: shard-${{ matrix.shard }}
          path: out/shard-${{ matrix.shard }}

  merge:
    needs: shard
    if: always()
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - run: cargo build --release
      - uses: actions/download-artifact@v4
        with:
          path: shards
      # Exit status of the merged run: 0 all pass, 1 a check failed, 2 an error.
      - run: ./target/release/mechlab merge shards/shard-* --out out --junit out/junit.xml
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: mechlab-results
          path: out
