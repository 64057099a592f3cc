"""Calibration error against the number of points (practical exercise 2c/2d).

Shows why 2 points are the minimum of X_robot = G R(theta) X_cam + P (4 unknowns, 2 equations per
point: with 2 points the fit is exact, the residual is 0 whatever the noise, so noise goes straight
into the map and nothing reveals a wrong point; the mirror of the image cannot be told either), and
how the validation error falls with 2, 3, 4, 8, 16 points under pixel and placement noise.

Synthetic pairs from the Katana overhead camera's true map (1.91 mm/px, measured by `lfd calibrate`)
so hundreds of trials run in seconds; each trial fits with every method and validates on 10 new,
noise-free points. Prints a table (median and 90th-percentile validation RMS in mm) and writes
data/experiments/calibration_points/{table.csv, error_vs_points.png, metrics.json}.

    python experiments/calibration_points.py [--trials 200] [--seed 0]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from lfd.io.metrics import write_metrics
from lfd.learn.calibration import METHODS, fit_calibration, pixel_to_camera_plane, rotation_2d
from lfd.paths import default_data_dir

G, THETA, P = 0.00191, -np.pi / 2, np.array([0.660, 0.608])


def truth(uv: np.ndarray) -> np.ndarray:
    return G * pixel_to_camera_plane(uv, True) @ rotation_2d(THETA).T + P


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pixel-noise", type=float, default=0.5, help="centroid noise std [px]")
    ap.add_argument("--placement-noise", type=float, default=0.001, help="placement noise std [m]")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    out = default_data_dir() / "experiments" / "calibration_points"
    out.mkdir(parents=True, exist_ok=True)
    counts = (2, 3, 4, 8, 16)
    # the reachable table region seen by the overhead camera, in pixels
    lo, hi = np.array([150.0, 150.0]), np.array([500.0, 330.0])
    res: dict[str, dict[int, np.ndarray]] = {m: {} for m in METHODS}
    fit_res: dict[int, list[float]] = {}
    for n in counts:
        errs = {m: [] for m in METHODS}
        for _ in range(args.trials):
            uv = rng.uniform(lo, hi, (n, 2))
            xy = truth(uv) + rng.normal(0, args.placement_noise, (n, 2))
            uvn = uv + rng.normal(0, args.pixel_noise, (n, 2))
            val = rng.uniform(lo, hi, (10, 2))
            for m in METHODS:
                cal = fit_calibration(uvn, xy, m, flip_v=True if n == 2 else None, rng=rng)
                errs[m].append(cal.rms_error_m(val, truth(val)) * 1000)
                if m == "two-stage":
                    fit_res.setdefault(n, []).append(cal.rms_m * 1000)
        for m in METHODS:
            res[m][n] = np.array(errs[m])
    lines = ["points," + ",".join(f"{m}_median_mm,{m}_p90_mm" for m in METHODS) + ",fit_rms_median_mm"]
    print(f"validation RMS [mm], pixel noise {args.pixel_noise} px, placement noise {args.placement_noise*1000} mm, "
          f"{args.trials} trials")
    print(f"{'points':>6} " + " ".join(f"{m:>18}" for m in METHODS) + "   fit residual")
    for n in counts:
        cells = [f"{np.median(res[m][n]):7.2f} ({np.percentile(res[m][n], 90):6.2f})" for m in METHODS]
        print(f"{n:>6} " + " ".join(f"{c:>18}" for c in cells) + f"   {np.median(fit_res[n]):.2f}")
        lines.append(f"{n}," + ",".join(f"{np.median(res[m][n]):.4f},{np.percentile(res[m][n], 90):.4f}"
                                        for m in METHODS) + f",{np.median(fit_res[n]):.4f}")
    (out / "table.csv").write_text("\n".join(lines) + "\n")
    # a wrong point among 8: least squares vs robust
    wrong = {m: [] for m in METHODS}
    for _ in range(args.trials):
        uv = rng.uniform(lo, hi, (8, 2))
        xy = truth(uv) + rng.normal(0, args.placement_noise, (8, 2))
        xy[0] += rng.normal(0, 0.03, 2)
        val = rng.uniform(lo, hi, (10, 2))
        for m in METHODS:
            wrong[m].append(fit_calibration(uv + rng.normal(0, args.pixel_noise, (8, 2)), xy, m, rng=rng)
                            .rms_error_m(val, truth(val)) * 1000)
    print("8 points, one placed ~3 cm wrong: median validation RMS [mm] " +
          ", ".join(f"{m} {np.median(v):.2f}" for m, v in wrong.items()))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for m in METHODS:
        ax.plot(counts, [np.median(res[m][n]) for n in counts], "o-", label=m)
    ax.plot(counts, [np.median(fit_res[n]) for n in counts], "k:", label="fit residual (two-stage)")
    ax.set_xscale("log", base=2)
    ax.set_xticks(counts, [str(c) for c in counts])
    ax.set_xlabel("calibration points")
    ax.set_ylabel("validation RMS [mm] (median)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "error_vs_points.png", dpi=110)
    write_metrics(out, {
        "trials": args.trials, "pixel_noise_px": args.pixel_noise, "placement_noise_m": args.placement_noise,
        "validation_rms_mm_median": {m: {str(n): float(np.median(res[m][n])) for n in counts} for m in METHODS},
        "validation_rms_mm_p90": {m: {str(n): float(np.percentile(res[m][n], 90)) for n in counts} for m in METHODS},
        "fit_rms_mm_median": {str(n): float(np.median(fit_res[n])) for n in counts},
        "one_wrong_point_8_validation_rms_mm_median": {m: float(np.median(v)) for m, v in wrong.items()},
        "seed": args.seed})
    print(f"-> {Path(out)}")


if __name__ == "__main__":
    main()
