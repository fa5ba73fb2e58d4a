#!/usr/bin/env python3
"""Side-by-side benchmark of Mitsuba 3 and ember on the classic Cornell box.

Both renderers render the references' ``cbox_classic`` scene (256x256, path
tracer, max depth 8, Russian roulette from depth 5, box filter, independent
sampler) with the same thread count, in the same run, at each spp of
``--spp``. For each render it records

- the load time (Mitsuba: ``load_file``, which builds its BVH; ember: the
  process time not spent rendering), the accelerator build time where the
  renderer reports it (ember), and the wall time of the render call itself
  (Mitsuba: ``mi.render`` up to an evaluated image, so it includes the
  llvm variant's JIT compilation — Dr.Jit caches kernels on disk, so only
  the first run ever pays the full compile; ember: ``render_time_s`` from
  its EXR header, the render loop);
- the RMSE over all pixels and channels against ``reference.exr``;

fits ``RMSE = C * time^slope`` per renderer over the spp levels, and reports
the time each needs to reach the same RMSE (the RMSE of each Mitsuba render
at the largest spp, and ``--target-rmse``) — from the fit and by log-log
interpolation between the two spp levels around it, for every renderer
(also when ember runs alone) — and ember's ratio of those times to each
Mitsuba variant's (from the fits).

Requirements: ``pip install mitsuba numpy`` (``scalar_rgb`` works as
installed; ``llvm_ad_rgb`` needs LLVM, e.g. ``apt-get install -y libllvm19``).

Usage::

    python3 bench/mitsuba_vs_ember.py target/release/ember ../shared/references \\
        [--spp 16,64,256] [--variants scalar_rgb,llvm_ad_rgb] [--threads 2] \\
        [--ember-set integrator=path] [--ember-also adaptive=on] [--json results.json]

``--ember-also adaptive=on`` adds a second ember row per spp level with
adaptive sampling (docs/benchmarks.md, "Adaptive sampling"), so that the
like-for-like comparison (uniform spp, as Mitsuba renders) and the
time-to-error comparison come out of one run.

Until ember's ``path`` integrator exists, ``--ember-set integrator=simple``
runs ember's direct-lighting integrator: its RMSE is then that of a
different (biased) image and the equal-RMSE ratios are meaningless.
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENE = "cbox_classic"


def parse_args():
    here = Path(__file__).resolve().parent
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("ember", type=Path, help="path to the ember binary")
    p.add_argument("references", type=Path, help="the references directory (holds cbox_classic/)")
    p.add_argument("--scene", type=Path, default=here.parent / "scenes" / "cornell.toml",
                   help="ember's translation of the scene (default: scenes/cornell.toml)")
    p.add_argument("--spp", default="16,64,256", help="comma-separated spp levels")
    p.add_argument("--variants", default="scalar_rgb,llvm_ad_rgb",
                   help="Mitsuba variants, comma-separated (empty: skip Mitsuba)")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeat", type=int, default=1, help="renders per (renderer, spp); the fastest counts")
    p.add_argument("--ember-set", action="append", default=[],
                   help="extra ember setting key=value (repeatable), e.g. integrator=path")
    p.add_argument("--ember-also", action="append", default=[],
                   help="render ember once more per spp level with this extra setting (repeatable), "
                        "in the same run, e.g. adaptive=on")
    p.add_argument("--skip-ember", action="store_true")
    p.add_argument("--target-rmse", type=float, default=0.0118,
                   help="an extra RMSE to compare times at (default: the Cycles figure of issue 8)")
    p.add_argument("--json", type=Path, help="write all measurements here")
    return p.parse_args()


def rmse(image, reference):
    import numpy as np
    d = np.asarray(image, dtype=np.float64)[..., :3] - np.asarray(reference, dtype=np.float64)[..., :3]
    return float(np.sqrt(np.mean(d * d)))


def measurement(renderer, spp, repeat, load, build, wall, image, reference):
    """One render's row: times, RMSE against the reference, samples/s (256² pixels)."""
    return {"renderer": renderer, "spp": spp, "repeat": repeat,
            "load_s": load, "build_s": build, "render_s": wall,
            "rmse": rmse(image, reference),
            "samples_per_s": 256 * 256 * spp / wall}


def faster(best, row):
    """The faster of two repeats (``best`` may be None)."""
    return row if best is None or row["render_s"] < best["render_s"] else best


def read_rgb(path):
    """The R, G, B layer of an EXR (ember writes variance layers too)."""
    import mitsuba as mi
    import numpy as np
    bitmap = mi.Bitmap(str(path))
    for name, layer in bitmap.split():
        if name == "<root>":
            return np.array(layer)
    return np.array(bitmap)


def mitsuba_runs(variant, xml, reference, spp_levels, threads, repeat):
    import mitsuba as mi
    import drjit as dr
    import numpy as np
    mi.set_variant(variant)
    dr.set_thread_count(threads)
    rows = []
    for spp in spp_levels:
        best = None
        for r in range(repeat):
            t0 = time.perf_counter()
            scene = mi.load_file(str(xml), spp=spp, seed=r)
            load = time.perf_counter() - t0
            t1 = time.perf_counter()
            image = mi.render(scene, spp=spp, seed=r)
            dr.eval(image)
            pixels = np.array(image)
            wall = time.perf_counter() - t1
            best = faster(best, measurement(f"mitsuba {variant}", spp, r, load, None, wall,
                                            pixels, reference))
        print(f"  {best['renderer']:22s} {spp:5d} spp: render {best['render_s']:7.3f} s "
              f"(load {best['load_s']:.3f} s), RMSE {best['rmse']:.5f}", flush=True)
        rows.append(best)
    return rows


def ember_runs(ember, scene, reference, spp_levels, threads, repeat, extra, name="ember"):
    rows = []
    settings = ["sampler=independent", "max_depth=8", "rr_depth=5", "rr=on", "filter=box"] + extra
    with tempfile.TemporaryDirectory() as tmp:
        for spp in spp_levels:
            best = None
            for r in range(repeat):
                out = Path(tmp) / f"ember_{spp}_{r}.exr"
                cmd = [str(ember), "render", str(scene), "--spp", str(spp), "--threads", str(threads),
                       "--seed", str(r), "-o", str(out), "--no-png", "--quiet"]
                for s in settings:
                    cmd += ["--set", s]
                t0 = time.perf_counter()
                done = subprocess.run(cmd, capture_output=True, text=True)
                total = time.perf_counter() - t0
                if done.returncode != 0:
                    sys.exit(f"ember failed: {' '.join(cmd)}\n{done.stderr}")
                wall = float(re.search(r"([0-9.]+) s wall", done.stderr).group(1))
                build = re.search(r"built in ([0-9.]+) ms", done.stderr)
                build = float(build.group(1)) / 1e3 if build else None
                best = faster(best, measurement(name, spp, r, total - wall, build, wall,
                                                read_rgb(out), reference))
            print(f"  {name:22s} {spp:5d} spp: render {best['render_s']:7.3f} s "
                  f"(load+build {best['load_s']:.3f} s), RMSE {best['rmse']:.5f}", flush=True)
            rows.append(best)
    return rows


def fit(rows):
    """Least-squares RMSE = C * time^slope on log-log axes."""
    xs = [math.log(r["render_s"]) for r in rows]
    ys = [math.log(r["rmse"]) for r in rows]
    n = len(xs)
    if n < 2:
        return None
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0:
        return None
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return {"slope": slope, "constant": math.exp(my - slope * mx)}


def time_to(f, target):
    return (target / f["constant"]) ** (1.0 / f["slope"]) if f and f["slope"] < 0 else float("nan")


def interpolated_time(rows, target):
    """The render time at RMSE ``target`` by log-log interpolation between
    the two spp levels whose RMSEs bracket it (NaN when none do): local,
    where the fit spans all levels."""
    for a, b in zip(rows, rows[1:]):
        lo, hi = sorted((a["rmse"], b["rmse"]))
        if lo <= target <= hi and a["rmse"] != b["rmse"]:
            w = (math.log(target) - math.log(a["rmse"])) / (math.log(b["rmse"]) - math.log(a["rmse"]))
            return math.exp(math.log(a["render_s"])
                            + w * (math.log(b["render_s"]) - math.log(a["render_s"])))
    return float("nan")


def main():
    args = parse_args()
    spp_levels = [int(s) for s in args.spp.split(",") if s]
    refs = args.references / SCENE
    xml = refs / "scene.xml"
    reference = read_rgb(refs / "reference.exr")
    print(f"scene {xml}, {args.threads} threads, spp {spp_levels}")
    results = {}
    for variant in [v for v in args.variants.split(",") if v]:
        try:
            results[f"mitsuba {variant}"] = mitsuba_runs(variant, xml, reference, spp_levels,
                                                        args.threads, args.repeat)
        except Exception as e:  # a variant that cannot start (no LLVM) is reported, not fatal
            print(f"  mitsuba {variant}: unavailable ({e})")
    if not args.skip_ember:
        results["ember"] = ember_runs(args.ember, args.scene, reference, spp_levels, args.threads,
                                      args.repeat, args.ember_set)
        for extra in args.ember_also:
            name = f"ember {extra}"
            results[name] = ember_runs(args.ember, args.scene, reference, spp_levels, args.threads,
                                       args.repeat, args.ember_set + [extra], name)
    fits = {name: fit(rows) for name, rows in results.items()}
    print("\nfits RMSE = C * time^slope:")
    for name, f in fits.items():
        if f:
            print(f"  {name:22s} slope {f['slope']:+.3f}, C {f['constant']:.4f}")
    targets = [rows[-1]["rmse"] for name, rows in results.items() if name.startswith("mitsuba")]
    targets.append(args.target_rmse)
    reach = {}
    print("\ntime to reach each RMSE, per renderer (fit; log-log interpolation between spp levels):")
    for target in targets:
        for name, rows in results.items():
            t_fit, t_interp = time_to(fits[name], target), interpolated_time(rows, target)
            # None (JSON null) where a time is not defined, not NaN.
            reach.setdefault(name, []).append({
                "rmse": target,
                "fit_s": None if math.isnan(t_fit) else t_fit,
                "interpolated_s": None if math.isnan(t_interp) else t_interp})
            print(f"  RMSE {target:.5f}: {name:22s} {t_fit:8.3f} s (fit), "
                  f"{t_interp:8.3f} s (interpolated)")
    comparisons = []
    embers = [name for name in fits if name.startswith("ember")]
    others = [name for name in fits if not name.startswith("ember")]
    if embers and others:
        print("\ntime to reach the same RMSE (from the fits), ember / other:")
        for target in targets:
            for ember_name in embers:
                t_ember = time_to(fits[ember_name], target)
                for name in others:
                    t_other = time_to(fits[name], target)
                    ratio = t_ember / t_other
                    comparisons.append({"rmse": target, "ember": ember_name, "other": name,
                                        "ember_s": t_ember, "other_s": t_other, "ratio": ratio})
                    print(f"  RMSE {target:.5f}: {ember_name} {t_ember:8.3f} s, {name} "
                          f"{t_other:8.3f} s, ratio {ratio:.3f}")
    if args.json:
        args.json.write_text(json.dumps({"threads": args.threads, "spp": spp_levels,
                                         "ember_settings": args.ember_set, "results": results,
                                         "fits": fits, "time_to_rmse": reach,
                                         "equal_rmse": comparisons,
                                         "cpu_count": os.cpu_count()}, indent=2))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
