#!/usr/bin/env bash
# scripts/fuzz.sh: runs the fuzz targets of solver-wasm/fuzz (cargo-fuzz, libFuzzer) for a bounded time.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]     default 60 s each, targets gltf obj job, one after another
#
# Each target starts from its committed corpus (solver-wasm/fuzz/corpus/<target>) and the hand-written
# seeds (solver-wasm/fuzz/seeds/<target>); afterwards the corpus is merged down to the inputs that add
# coverage, so it stays small enough to commit. Limits per input: 10 s (a hang), 2 GB resident and
# 512 MB in one allocation (unbounded allocation). A crash is written to
# solver-wasm/fuzz/artifacts/<target>/ and the script exits non-zero: copy the file into
# solver-wasm/fuzz/regressions/<target>/ and fix it; `cargo test --test robustness` replays every
# seed, corpus and regression input through the same code on each run.
#
# Needs cargo-fuzz (`cargo install cargo-fuzz`). libFuzzer needs unstable compiler flags: the script uses
# a nightly toolchain when rustup has one, else the stable one with RUSTC_BOOTSTRAP=1. Run it niced on a
# shared machine: `nice -n 19 scripts/fuzz.sh 600`.
set -euo pipefail
seconds="${1:-60}"
shift || true
targets=("$@")
[ "${#targets[@]}" -eq 0 ] && targets=(gltf obj job)
cd "$(dirname "$0")/../solver-wasm/fuzz"
export PATH="${CARGO_HOME:-$HOME/.cargo}/bin:$PATH"
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "fuzz.sh: cargo-fuzz is not installed: run \`cargo install cargo-fuzz\`" >&2
  exit 1
fi
toolchain=()
if rustup run nightly rustc --version >/dev/null 2>&1; then
  toolchain=(+nightly)
else
  export RUSTC_BOOTSTRAP=1
fi
# No sanitizer (-s none): the crate is safe Rust; what is hunted is panics, hangs and huge allocations.
status=0
for target in "${targets[@]}"; do
  mkdir -p "corpus/$target" "artifacts/$target" "seeds/$target"
  echo "fuzz.sh: $target for $seconds s"
  cargo "${toolchain[@]}" fuzz build -O -s none "$target" 2>&1 | tail -n 1
  if ! cargo "${toolchain[@]}" fuzz run -O -s none "$target" "corpus/$target" "seeds/$target" -- \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=512 -max_len=65536 \
      -artifact_prefix="artifacts/$target/" -print_final_stats=1 2>"artifacts/$target.log"; then
    echo "fuzz.sh: $target FAILED; see solver-wasm/fuzz/artifacts/$target.log and artifacts/$target/" >&2
    status=1
  fi
  grep -E "^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::peak_rss_mb|Done [0-9]+ runs)" "artifacts/$target.log" || true
  # Keep only the inputs that add coverage (edges only: a small corpus to commit).
  rm -rf "corpus/$target.min" && mkdir -p "corpus/$target.min"
  cargo "${toolchain[@]}" fuzz run -O -s none "$target" "corpus/$target.min" "corpus/$target" -- -merge=1 -use_counters=0 -use_value_profile=0 -use_cmp=0 \
      -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=512 -max_len=65536 >/dev/null 2>&1 \
    && rm -rf "corpus/$target" && mv "corpus/$target.min" "corpus/$target"
  echo "fuzz.sh: $target corpus: $(ls "corpus/$target" | wc -l) files, $(du -sh "corpus/$target" | cut -f1)"
done
exit $status
