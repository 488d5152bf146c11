#!/usr/bin/env bash
# On a machine with a real GPU: build, run the CPU/GPU differential tests on it, and time both
# backends stage by stage. One command, a few minutes; prints a short summary last.
# Record the summary in BENCHMARKS.md with the card's name. CI never runs this.
set -euo pipefail
cd "$(dirname "$0")/.."
log=${GPU_CHECK_LOG:-target/gpu-check}
mkdir -p "$log"

if ! ldconfig -p 2>/dev/null | grep -q libvulkan; then
  echo "warning: no Vulkan loader (libvulkan.so.1) found; wgpu will not see the GPU" >&2
fi
cargo build --release --quiet
./target/release/conetrace adapters | tee "$log/adapters.txt"

set +e
PROPTEST_CASES=${PROPTEST_CASES:-64} \
  cargo test --release --test differential -- --nocapture 2>&1 | tee "$log/differential.txt"
tests=${PIPESTATUS[0]}
set -e

./target/release/conetrace bench --backend gpu --voxels 64,128 --size 1280x720 --frames 5 \
  --json "$log/bench.json" | tee "$log/bench.txt"
# The same with seven diffuse cones instead of nine (README, "Fewer diffuse cones").
printf 'diffuse_cone_count = 7\n' > "$log/cones7.toml"
./target/release/conetrace bench --backend gpu --voxels 64 --size 1280x720 --frames 5 \
  --settings "$log/cones7.toml" --json "$log/bench-cones7.json" | tee "$log/bench-cones7.txt"

# The glass scene with and without the specular cones' extra bounce (BENCHMARKS.md, "mirrors and
# glass one bounce ahead").
printf 'specular_extra_bounce = false\n' > "$log/no-extra.toml"
./target/release/conetrace bench --backend gpu --scene glass --voxels 64 --size 1280x720 --frames 5 \
  --json "$log/bench-glass.json" | tee "$log/bench-glass.txt"
./target/release/conetrace bench --backend gpu --scene glass --voxels 64 --size 1280x720 --frames 5 \
  --settings "$log/no-extra.toml" --json "$log/bench-glass-no-extra.json" \
  | tee "$log/bench-glass-no-extra.txt"

# The viewer's frame rate at 1280x720, 64^3, in a virtual X server (its title line names the
# adapter that presented: a GPU whose driver cannot present to Xvfb shows up as such).
if command -v xvfb-run >/dev/null 2>&1; then
  timeout 300 xvfb-run -a -s "-screen 0 1920x1080x24" ./target/release/conetrace view \
    --width 1280 --height 720 --voxels 64 --exit-after-frames 120 2>&1 \
    | grep "conetrace ·" > "$log/view.txt" || echo "view did not run under xvfb-run" > "$log/view.txt"
else
  echo "no xvfb-run: the viewer's frame rate is not measured (apt-get install xvfb xauth)" > "$log/view.txt"
fi

echo
echo "== gpu-check summary =="
grep -m1 "GPU tests run on" "$log/differential.txt" || head -n1 "$log/adapters.txt"
grep "test result" "$log/differential.txt" | tail -n1
echo "differential tests: $([ "$tests" -eq 0 ] && echo identical bytes on every stage || echo FAILED, see $log/differential.txt)"
grep -E "^cornell at|^\| total" "$log/bench.txt"
echo "with diffuse_cone_count = 7: $(grep -E "^\| total" "$log/bench-cones7.txt")"
echo "glass: $(grep -E "^\| total" "$log/bench-glass.txt"); without the extra bounce: $(grep -E "^\| total" "$log/bench-glass-no-extra.txt")"
echo "view: $(cat "$log/view.txt")"
echo "targets (BENCHMARKS.md): GPU total at 1280x720 <= 1 ms at 64^3 and <= 3 ms at 128^3"
exit "$tests"
