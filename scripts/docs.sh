#!/usr/bin/env bash
# Renders every picture and table of the README from the code, into docs/. Needs a release
# build (it builds one) and ImageMagick's `convert` for the crops and side-by-side sheets
# (`apt-get install imagemagick`). The truths take a while: 4096 samples per pixel at 320×180
# for each built-in scene (about 3 minutes each on 2 cores); set SPP to trade noise for time.
set -euo pipefail
cd "$(dirname "$0")/.."

spp="${SPP:-4096}"
cargo build --release --quiet
ct="$PWD/target/release/conetrace"
command -v convert >/dev/null || { echo "docs.sh needs ImageMagick's convert" >&2; exit 1; }
work=target/docs-work   # truths and per-resolution images: reproducible, not committed
mkdir -p docs/crops docs/accuracy "$work/truth"

# The built-in scenes at 1280×720 and the voxel levels of the default scene.
for scene in cornell glossy glass emissive leak; do
  "$ct" render --scene "$scene" --out "docs/$scene.png" --quiet
done
"$ct" voxels --levels 0,1,2,3 --out-dir docs/voxels --quiet

# Before and after of the two artefacts #9 names, cropped and enlarged 3×:
# the saw-tooth at the foot of the short box (surface voxels) and contour bands (no dither,
# shown with the contrast stretched).
"$ct" render --voxelize surface --out /tmp/docs-surface.png --quiet
convert /tmp/docs-surface.png -crop 260x110+620+560 -scale 300% docs/crops/sawtooth-before.png
convert docs/cornell.png -crop 260x110+620+560 -scale 300% docs/crops/sawtooth-after.png
"$ct" render --disable dither --out /tmp/docs-nodither.png --quiet
for f in nodither:dither-before cornell:dither-after; do
  src="${f%%:*}"; dst="${f##*:}"
  img=/tmp/docs-nodither.png; [ "$src" = cornell ] && img=docs/cornell.png
  convert "$img" -crop 200x100+460+180 -level 55%,80% -scale 300% "docs/crops/$dst.png"
done

# The diffuse level cap: the corner behind the tall box without it (cones that read their own
# wall) and with it (the default), cropped and enlarged 2×.
printf 'diffuse_level_cap = 1.0\n' > /tmp/docs-nocap.toml
"$ct" render --settings /tmp/docs-nocap.toml --out /tmp/docs-nocap.png --quiet
convert /tmp/docs-nocap.png -crop 320x260+300+400 +repage -scale 200% docs/crops/levelcap-before.png
convert docs/cornell.png -crop 320x260+300+400 +repage -scale 200% docs/crops/levelcap-after.png

# Contact occlusion: the floor under the glossy scene's spheres without it (the cones start
# inside the spheres: a bright ring) and with it (the default), cropped and enlarged 2×.
printf 'contact_occlusion = false\n' > /tmp/docs-nocontact.toml
"$ct" render --scene glossy --settings /tmp/docs-nocontact.toml --out /tmp/docs-nocontact.png --quiet
convert /tmp/docs-nocontact.png -crop 520x130+420+540 +repage -scale 200% docs/crops/contact-before.png
convert docs/glossy.png -crop 520x130+420+540 +repage -scale 200% docs/crops/contact-after.png

# Shadows: the glossy spheres' shadows by shadow cones (`direct_shadows = "cones"`: their
# outline steps once per voxel) and by rays against the triangles (the default), 2× crops.
printf 'direct_shadows = "cones"\n' > /tmp/docs-cones.toml
"$ct" render --scene glossy --settings /tmp/docs-cones.toml --out /tmp/docs-cones.png --quiet
convert /tmp/docs-cones.png -crop 520x150+380+530 +repage -scale 200% docs/crops/shadows-cones.png
convert docs/glossy.png -crop 520x150+380+530 +repage -scale 200% docs/crops/shadows-rays.png

# Supersampling: the glossy spheres at 320×180 with 1 and 16 samples per pixel, 4× crops.
for n in 1 16; do
  "$ct" render --scene glossy --width 320 --height 180 --samples-per-pixel "$n" --out "/tmp/docs-aa-$n.png" --quiet
  convert "/tmp/docs-aa-$n.png" -crop 110x70+100+100 +repage -scale 400% "docs/crops/aa-$n.png"
done

# The leak scene three ways: the default anisotropic voxels, the same with the occluding face
# blend, isotropic voxels.
printf 'anisotropic = false\n' > /tmp/docs-iso.toml
printf 'face_blend = "occluding"\n' > /tmp/docs-occluding.toml
"$ct" render --scene leak --settings /tmp/docs-iso.toml --out /tmp/docs-leak-iso.png --quiet
"$ct" render --scene leak --settings /tmp/docs-occluding.toml --out /tmp/docs-leak-occluding.png --quiet
convert docs/leak.png /tmp/docs-leak-occluding.png /tmp/docs-leak-iso.png \
  -crop 690x690+295+15 +repage -resize 50% -bordercolor white -border 6x0 +append \
  docs/crops/leak-faces.png

# The animation example: every other frame of 12 in a strip (the APNG is not committed).
"$ct" animate --scene examples/animation.toml --frames 12 --out-dir "$work/animation" --quiet >/dev/null
convert "$work"/animation/frame_00{00,02,04,06,08,10}.png -crop 360x360+140+0 +repage -resize 50% +append docs/animation-strip.png

# One-bounce truths, and the accuracy table: every scene at 32³..256³ against its truth.
table=docs/accuracy/table.md
: > "$table"
for scene in cornell glossy glass emissive leak; do
  truth="$work/truth/$scene.exr"
  [ -f "$truth" ] || "$ct" truth --scene "$scene" --width 320 --height 180 --bounces 1 \
    --spp "$spp" --out "$truth" --quiet
  "$ct" sweep --scene "$scene" --truth "$truth" --resolutions 32,64,128,256 \
    --out-dir "$work/$scene" --quiet
  cp "$work/$scene/sweep.json" "docs/accuracy/$scene.json"
  cat "$work/$scene/sweep.md" >> "$table"
  echo >> "$table"
done

# The same table with `face_blend = "occluding"` (README, "Light through thin walls").
occluding=docs/accuracy/occluding.md
: > "$occluding"
for scene in cornell glossy glass emissive leak; do
  "$ct" sweep --scene "$scene" --truth "$work/truth/$scene.exr" --settings /tmp/docs-occluding.toml \
    --resolutions 32,64,128,256 --out-dir "$work/occluding-$scene" --quiet
  cat "$work/occluding-$scene/sweep.md" >> "$occluding"
  echo >> "$occluding"
done
# The same table with shadow cones (README, "Shadows by rays"); `emissive` has no point light.
cones=docs/accuracy/cones.md
: > "$cones"
for scene in cornell glossy glass leak; do
  "$ct" sweep --scene "$scene" --truth "$work/truth/$scene.exr" --settings /tmp/docs-cones.toml \
    --resolutions 32,64,128,256 --out-dir "$work/cones-$scene" --quiet
  cat "$work/cones-$scene/sweep.md" >> "$cones"
  echo >> "$cones"
done
convert "$work/glass/vct64.png" "$work/truth/glass.png" -scale 200% +append docs/crops/glass-vct-truth.png


# The bias experiments of the README ("Where the bias comes from"): brightness VCT/truth per
# resolution, with the defaults and with the three settings that take the effects apart.
bias=docs/accuracy/bias.md
printf '| scene | settings | 32³ | 64³ | 128³ | 256³ |\n|---|---|---:|---:|---:|---:|\n' > "$bias"
for scene in panel ball room; do
  truth="$work/truth/bias-$scene.exr"
  [ -f "$truth" ] || "$ct" truth --scene "examples/bias-$scene.toml" --bounces 1 \
    --spp "$spp" --out "$truth" --quiet
  for variant in defaults sides cap surface; do
    case $variant in
      defaults) : > /tmp/docs-bias.toml; label="defaults" ;;
      sides) printf 'one_sided_voxels = false\n' > /tmp/docs-bias.toml; label='`one_sided_voxels = false`' ;;
      # The level cap's and dilation's rows as they were measured, before one-sided voxels.
      cap) printf 'one_sided_voxels = false\ndiffuse_level_cap = 1.0\n' > /tmp/docs-bias.toml
        label='`one_sided_voxels = false`, `diffuse_level_cap = 1`' ;;
      surface) printf 'one_sided_voxels = false\ndiffuse_level_cap = 1.0\nvoxelize = "surface"\n' > /tmp/docs-bias.toml
        label='`one_sided_voxels = false`, `diffuse_level_cap = 1`, `voxelize = "surface"`' ;;
    esac
    "$ct" sweep --scene "examples/bias-$scene.toml" --truth "$truth" --settings /tmp/docs-bias.toml \
      --resolutions 32,64,128,256 --out-dir "$work/bias-$scene-$variant" --quiet >/dev/null
    row=$(awk -F'|' '/^\| [0-9]/ { printf " %s |", $7 }' "$work/bias-$scene-$variant/sweep.md" | tr -s ' ')
    echo "| \`bias-$scene\` | $label |$row" >> "$bias"
  done
done

# The compare report of the default scene against its truth, and the sweep plot.
"$ct" compare --truth "$work/truth/cornell.exr" --width 320 --height 180 --out-dir docs/report --quiet
convert docs/report/vct.png docs/report/truth.png docs/report/error.png docs/report/bias.png -scale 150% +append docs/report/sheet.png
cp "$work/cornell/plot.svg" docs/sweep/plot.svg
cp "$work/cornell/sweep.json" docs/sweep/sweep.json
echo "wrote docs/*.png, docs/crops/, docs/accuracy/, docs/report/, docs/sweep/"
