#!/usr/bin/env bash
# The GPU check, ready for a lent machine with a real GPU (a few minutes of it): builds the
# release binary where cargo is there (else uses a carried target/release/bumpbake), says what
# the device is and which memory path it gets, and runs the benchmark parts that say something
# about a GPU: the stage table with in-pipeline against alone GPU time, the codec table (where
# mtpng on every idle core may beat the one-thread encoder), the roofline (bake GB/s
# against the card's peak), start-up, each added layer's cost, AO's cost against the plain
# bake (issue 25's target: 4096², 16 slices, at most 20 plain bakes), and both memory paths on
# one 8192² bake.
#
#   bash bench/gpu.sh [OUT]     (OUT defaults to $OUT, else bench/gpu)
set -euo pipefail
out=${1:-${OUT:-bench/gpu}}
mkdir -p "$out"
bin=target/release/bumpbake
# A lent machine may have no network: then the carried binary is used (run: carry
# target/release/bumpbake, built here with `cargo build --release --locked`).
if command -v cargo >/dev/null; then
  cargo build --release --locked --offline 2>&1 | tail -2 || echo "gpu.sh: cargo could not build here; using $bin"
fi
test -x "$bin" || { echo "gpu.sh: no $bin and no cargo to build it" >&2; exit 2; }
{
  nvidia-smi --query-gpu=name,memory.total,memory.bus_width,clocks.max.memory --format=csv 2>/dev/null || true
  "$bin" devices
} | tee "$out/device.txt"
# Peak bandwidth = bus width / 8 × memory clock × 2 (double data rate); the roofline's "bake
# GB/s" over it is the bake shader's fraction (target ≥ 70 %).
"$bin" bench --out "$out" --sizes 4096,8192 --repeats 5 --peer-sizes 0 --bc5-sizes 4096 --codec-sizes 8192 2>&1 | tail -60 | tee "$out/bench.txt"
# What each added layer costs on the device (GPU ms per megatexel), against the plain bake.
"$bin" bench --layers --out "$out" --sizes 4096 --repeats 5 2>&1 | tail -12 | tee "$out/layers.txt"
"$bin" bench --decode --out "$out" --sizes 4096,8192 --repeats 3 2>&1 | tail -10 | tee "$out/decode.txt"
# AO per radius and slice count, and curvature, as multiples of the plain bake of a 4096² terrain.
"$bin" bench --ao --out "$out" --sizes 4096 --repeats 3 2>&1 | tail -16 | tee "$out/ao.txt"
# High poly to low poly by ray queries (target: at least 1 G rays/s); Blender is not there, so
# bumpbake alone.
"$bin" bench --transfer --out "$out" --sizes 4096 --samples 4 --repeats 3 2>&1 | tail -8 | tee "$out/transfer.txt"
for m in mapped staging; do
  "$bin" bake "$out/inputs/terrain_8192.png" -o "$out/m_$m.png" --bits 8 --memory "$m" --timings 2>&1 | tee "$out/memory_$m.txt"
done
cmp "$out/m_mapped.png" "$out/m_staging.png" && echo "gpu.sh: both memory paths wrote the same bytes" | tee -a "$out/bench.txt"
