#!/usr/bin/env bash
# Batch benchmark: a scene of N maps of S² texels baked by one `bumpbake batch` (one device,
# decode and encode overlapping the GPU) against `bumpbake bake` once per map in a loop, in the
# same run on the same machine. Prints maps per second for both (median of R batch runs).
set -euo pipefail
cd "$(dirname "$0")/.."
N=${N:-200}; S=${S:-512}; R=${R:-3}
cargo build --release --locked --quiet
rm -rf target/bench-scene
cargo run --release --locked --quiet --example make_scene -- target/bench-scene "$N" "$S" >/dev/null
BIN=$PWD/target/release/bumpbake
cd target/bench-scene
times=()
for _ in $(seq "$R"); do
  t0=$(date +%s.%N); "$BIN" batch scene.toml --force -q; t1=$(date +%s.%N)
  times+=("$(awk "BEGIN { print $t1 - $t0 }")")
done
batch=$(printf '%s\n' "${times[@]}" | sort -g | sed -n "$(( (R + 1) / 2 ))p")
mkdir -p loop
t0=$(date +%s.%N)
for f in maps/*.png; do "$BIN" bake "$f" -o "loop/$(basename "${f%.png}")_n.exr" --strength 8; done
t1=$(date +%s.%N)
loop=$(awk "BEGIN { print $t1 - $t0 }")
cmp -s out/m0000_n.exr loop/m0000_n.exr && same=yes || same=NO
printf 'maps: %d of %dx%d (16-bit PNG in, f16 EXR zip out), %s\n' "$N" "$S" "$S" "$("$BIN" devices | head -1)"
awk -v n="$N" -v r="$R" -v b="$batch" -v l="$loop" -v same="$same" 'BEGIN {
  printf "batch (median of %d): %8.2f s  %7.1f maps/s\n", r, b, n / b
  printf "bake per map, loop:   %8.2f s  %7.1f maps/s\n", l, n / l
  printf "speed-up: %.2fx; outputs byte-identical: %s\n", l / b, same
}'
