#!/usr/bin/env bash
# Error at equal time, the path tracer against Mitsuba 3: samples per second
# (scripts/truth-vs-mitsuba.sh) do not say which image is closer to converged after the same
# wait, because a sample of each estimates differently (conetrace's next-event estimation
# sends a shadow ray to every point light and one emitter per vertex, Mitsuba's to one emitter).
# For `cornell` at 1 and 8 bounces: a 4096-spp reference by each renderer, then Mitsuba at
# 256 spp, timed, and conetrace with `--time-limit` set to Mitsuba's time less its own start-up;
# each image's RMSE against both references. Prints a Markdown table for BENCHMARKS.md.
#
#   scripts/truth-error-vs-mitsuba.sh        (PYTHON names a Python with mitsuba and numpy)
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-python3}
conetrace=target/release/conetrace
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
size=(--width 320 --height 180)

seconds() { /usr/bin/time -f %e "$@" 2>&1 >/dev/null | tail -1; }

$conetrace export --scene cornell --out "$work/cornell" >/dev/null
echo "| bounces | renderer | seconds | spp | RMSE vs conetrace's reference | RMSE vs Mitsuba's reference |"
echo "|---:|---|---:|---:|---:|---:|"
for bounces in 1 8; do
    $conetrace truth --scene cornell "${size[@]}" --spp 4096 --bounces $bounces \
        --out "$work/ref.exr" --quiet
    "$python" scripts/mitsuba-render.py "$work/cornell" --spp 4096 --bounces $bounces \
        --out "$work/ref-mitsuba.exr" >/dev/null
    # Start-up and writing, what a 1-spp run costs, come off conetrace's limit.
    startup=$(seconds $conetrace truth --scene cornell "${size[@]}" --spp 1 --bounces $bounces \
        --out "$work/one.exr" --quiet)
    t_theirs=$(seconds "$python" scripts/mitsuba-render.py "$work/cornell" --spp 256 \
        --bounces $bounces --out "$work/mitsuba.exr")
    limit=$(echo "$t_theirs $startup" | awk '{ print ($1 - $2 > 0.1) ? $1 - $2 : 0.1 }')
    t_ours=$(seconds $conetrace truth --scene cornell "${size[@]}" --spp 4096 \
        --bounces $bounces --time-limit "$limit" --out "$work/ours.exr" --quiet)
    "$python" - "$bounces" "$t_ours" "$t_theirs" "$work" <<'PY'
import sys, numpy, mitsuba as mi
mi.set_variant("scalar_rgb")
bounces, t_ours, t_theirs, work = sys.argv[1:]
rgb = mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32
load = lambda name: numpy.array(mi.Bitmap(f"{work}/{name}").convert(*rgb))
refs = load("ref.exr"), load("ref-mitsuba.exr")
provenance = mi.Bitmap(f"{work}/ours.exr").metadata()["conetrace.provenance"]
ours_spp = int(dict(kv.split("=") for kv in provenance.split(";"))["spp"])
for name, seconds, spp in [("conetrace", t_ours, ours_spp), ("Mitsuba 3", t_theirs, 256)]:
    image = load("ours.exr" if name == "conetrace" else "mitsuba.exr")
    rmse = [numpy.sqrt(((image - r) ** 2).mean()) for r in refs]
    print(f"| {bounces} | {name} | {float(seconds):.2f} | {spp} | {rmse[0]:.5f} | {rmse[1]:.5f} |")
PY
done
