#!/usr/bin/env python3
"""Render a `conetrace export` directory with Mitsuba 3, the path tracer's external yardstick.

    python3 scripts/mitsuba-render.py EXPORT_DIR --spp 256 --bounces 8 --out mitsuba.exr

Needs `pip install mitsuba` and, for its `llvm_ad_rgb` variant, `apt-get install libllvm19`.
The mapping is the one `conetrace truth` uses: Kd is a two-sided diffuse BSDF (our surfaces
are two-sided, Mitsuba's `diffuse` is not), Ke an area emitter, point lights radiate
`intensity` W/sr, the camera is the export's vertical field of view, the pixel filter a box.
Mitsuba's `max_depth` counts the camera ray and the emitter hit: it is `bounces + 2`.
Only diffuse and emissive materials are mapped; the script refuses others rather than render
a different scene. It prints the render's own seconds and samples per second.
"""

import argparse
import json
import os
import sys
import tempfile
import time


def parse_mtl(path):
    materials, name = {}, None
    for line in open(path):
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        if words[0] == "newmtl":
            name = words[1]
            materials[name] = {}
        elif name is not None:
            materials[name][words[0]] = [float(w) for w in words[1:]]
    return materials


def split_obj(path, out_dir):
    """One OBJ per material (Mitsuba gives a mesh one BSDF), each with only its own vertices."""
    lists = {"v": [], "vn": [], "vt": []}
    faces, current = {}, None
    for line in open(path):
        words = line.split()
        if not words:
            continue
        if words[0] in lists:
            lists[words[0]].append(line)
        elif words[0] == "usemtl":
            current = words[1]
        elif words[0] == "f":
            faces.setdefault(current, []).append([w.split("/") for w in words[1:]])
    files = {}
    for name, polygons in faces.items():
        used = {kind: {} for kind in lists}
        out = {kind: [] for kind in lists}

        def local(kind, index):
            # OBJ indices count from 1; negative ones from the end of the list so far.
            i = int(index)
            i = i - 1 if i > 0 else len(lists[kind]) + i
            if i not in used[kind]:
                used[kind][i] = len(out[kind]) + 1
                out[kind].append(lists[kind][i])
            return str(used[kind][i])

        lines = []
        for polygon in polygons:
            corners = []
            for parts in polygon:
                kinds = ["v", "vt", "vn"][: len(parts)]
                corners.append("/".join(local(k, p) if p else "" for k, p in zip(kinds, parts)))
            lines.append("f " + " ".join(corners) + "\n")
        files[name] = os.path.join(out_dir, f"{name}.obj")
        with open(files[name], "w") as f:
            for kind in lists:
                f.writelines(out[kind])
            f.writelines(lines)
    return files


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("export_dir")
    parser.add_argument("--spp", type=int, default=256)
    parser.add_argument("--bounces", type=int, default=8)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=180)
    parser.add_argument("--out", default="mitsuba.exr")
    parser.add_argument("--variant", default="llvm_ad_rgb")
    args = parser.parse_args()

    import mitsuba as mi

    mi.set_variant(args.variant)
    camera = json.load(open(os.path.join(args.export_dir, "camera.json")))
    materials = parse_mtl(os.path.join(args.export_dir, "scene.mtl"))
    work = tempfile.mkdtemp(prefix="mitsuba-")
    meshes = split_obj(os.path.join(args.export_dir, "scene.obj"), work)

    scene = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": args.bounces + 2},
        "sensor": {
            "type": "perspective",
            "fov": camera["vfov_deg"],
            "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=camera["eye"], target=camera["target"], up=camera["up"]
            ),
            "film": {
                "type": "hdrfilm",
                "width": args.width,
                "height": args.height,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": args.spp},
        },
    }
    for name, path in meshes.items():
        m = materials[name]
        if any(m.get("Ks", [0])) or m.get("d", [1])[0] < 1:
            sys.exit(f"{name}: only diffuse and emissive materials map to Mitsuba here")
        shape = {
            "type": "obj",
            "filename": path,
            "face_normals": False,
            "bsdf": {
                "type": "twosided",
                "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["Kd"]}},
            },
        }
        if any(m.get("Ke", [0])):
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": m["Ke"]}}
        scene[f"mesh_{name}"] = shape
    for i, light in enumerate(camera.get("point_lights", [])):
        scene[f"light_{i}"] = {
            "type": "point",
            "position": light["position"],
            "intensity": {"type": "rgb", "value": light["intensity"]},
        }

    loaded = mi.load_dict(scene)
    start = time.perf_counter()
    image = mi.render(loaded, spp=args.spp)
    mi.Bitmap(image).write(args.out)
    seconds = time.perf_counter() - start
    samples = args.width * args.height * args.spp
    print(f"mitsuba {args.variant}: {seconds:.2f} s, {samples / seconds / 1e6:.2f} M samples/s")


if __name__ == "__main__":
    main()
