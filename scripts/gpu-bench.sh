#!/usr/bin/env bash
# scripts/gpu-bench.sh: build and run the native GPU benchmark (issue 7) on a machine with a real
# Vulkan GPU, in a few minutes. Prints the adapter, then per body size (27k, 107k, 428k, 1.7M
# triangles) CPU PCG vs GPU PCG vs the direct Cholesky (medians, iterations), a summary table and
# the crossover; writes the same as JSON to ${GPU_BENCH_JSON:-/tmp/gpu-bench.json}.
#
#   bash scripts/gpu-bench.sh                                   all four sizes
#   GPU_BENCH_MAX_TRIANGLES=500000 bash scripts/gpu-bench.sh    up to 428k
#   GPU_BENCH_RUNS=1 bash scripts/gpu-bench.sh                  one run a size (quicker)
#
# Needs Rust (cargo) and a Vulkan driver (vulkaninfo --summary lists the GPU). Set WGPU_BACKEND=vulkan
# (or metal, dx12) to pick the backend; the high-performance adapter is taken. A cold build takes
# 2-5 minutes (wgpu, faer); the runs about as long again on a 16-core machine. The adapter line must
# not say SOFTWARE: that is lavapipe or SwiftShader, whose figures show correctness only.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../solver-wasm"
command -v cargo >/dev/null 2>&1 || { echo "gpu-bench: cargo is missing (https://rustup.rs)" >&2; exit 1; }
if command -v nvidia-smi >/dev/null 2>&1; then
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true
fi
if command -v vulkaninfo >/dev/null 2>&1; then
  vulkaninfo --summary 2>/dev/null | grep -E "deviceName|deviceType" || true
fi
started=$(date +%s)
cargo build --release --features gpu,bench --example bench_gpu
echo "gpu-bench: built in $(( $(date +%s) - started )) s"
out="${GPU_BENCH_JSON:-/tmp/gpu-bench.json}"
"${CARGO_TARGET_DIR:-target}/release/examples/bench_gpu" --runs "${GPU_BENCH_RUNS:-3}" --json "$out"
echo "gpu-bench: done in $(( $(date +%s) - started )) s; JSON in $out"
