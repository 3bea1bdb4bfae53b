#!/usr/bin/env bash
# scripts/gpu-bench.sh: build and run the native GPU benchmark (issue 7) on a machine with a real
# Vulkan GPU, in a few minutes. Prints the adapter, then per body size (27k, 107k, 428k, 1.7M
# triangles) CPU PCG vs GPU PCG vs the direct Cholesky (medians, iterations) and the crossover;
# writes the same as JSON to ${GPU_BENCH_JSON:-/tmp/gpu-bench.json}.
#
#   bash scripts/gpu-bench.sh                        all four sizes
#   GPU_BENCH_MAX_TRIANGLES=500000 bash scripts/gpu-bench.sh    up to 428k
#
# Needs Rust (cargo) and a Vulkan driver (vulkaninfo --summary lists the GPU). Set WGPU_BACKEND=vulkan
# (or metal, dx12) to pick the backend; the high-performance adapter is taken.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../solver-wasm"
if command -v vulkaninfo >/dev/null 2>&1; then
  vulkaninfo --summary 2>/dev/null | grep -E "deviceName|deviceType" || true
fi
cargo build --release --features gpu --example bench_gpu
out="${GPU_BENCH_JSON:-/tmp/gpu-bench.json}"
exec "${CARGO_TARGET_DIR:-target}/release/examples/bench_gpu" --runs "${GPU_BENCH_RUNS:-3}" --json "$out"
