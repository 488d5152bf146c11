#!/usr/bin/env bash
# The path tracer against Mitsuba 3, side by side in one run: the same exported scene, size,
# samples and depth, each whole process timed (start-up, loading and writing included), and
# the two images' mean energy compared. Prints a Markdown table for BENCHMARKS.md.
#
#   scripts/truth-vs-mitsuba.sh [SPP]        (default 256; PYTHON names a Python with mitsuba)
#
# Needs `pip install mitsuba numpy` and `apt-get install libllvm19` (see the script it runs,
# scripts/mitsuba-render.py) and a release build (`cargo build --release`).
set -euo pipefail
cd "$(dirname "$0")/.."
spp=${1:-256}
python=${PYTHON:-python3}
conetrace=target/release/conetrace
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

seconds() { /usr/bin/time -f %e "$@" 2>&1 >/dev/null | tail -1; }

echo "| scene | triangles | bounces | conetrace | Mitsuba 3 | speed ratio | mean energy ratio |"
echo "|---|---:|---:|---:|---:|---:|---:|"
for scene in cornell examples/dense-sphere.toml; do
    name=$(basename "$scene" .toml)
    $conetrace export --scene "$scene" --out "$work/$name" >/dev/null
    triangles=$(grep -c '^f ' "$work/$name/scene.obj")
    for bounces in 1 8; do
        ours="$work/$name-b$bounces.exr"
        theirs="$work/$name-b$bounces-mitsuba.exr"
        t_ours=$(seconds $conetrace truth --scene "$scene" --width 320 --height 180 \
            --spp "$spp" --bounces "$bounces" --out "$ours" --quiet)
        t_theirs=$(seconds "$python" scripts/mitsuba-render.py "$work/$name" --spp "$spp" \
            --bounces "$bounces" --out "$theirs")
        energy=$("$python" - "$ours" "$theirs" <<'PY'
import sys, numpy, mitsuba as mi
mi.set_variant("scalar_rgb")
rgb = mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32
mean = [numpy.array(mi.Bitmap(p).convert(*rgb)).mean() for p in sys.argv[1:]]
print(f"{mean[0] / mean[1]:.4f}")
PY
)
        samples=$((320 * 180 * spp))
        echo "$name $triangles $bounces $t_ours $t_theirs $samples $energy" | awk '{
            printf "| %s | %d | %d | %.2f s (%.2f M samples/s) | %.2f s (%.2f M samples/s) | %.2f× | %s |\n",
                $1, $2, $3, $4, $6 / $4 / 1e6, $5, $6 / $5 / 1e6, $5 / $4, $7 }'
    done
done
