"""PCA recognition accuracy: eigenvectors, energy threshold, images per object, unseen lighting/yaw.

Answers the practical's exercise 1 questions in simulation. Collects (or reuses) two wrist-camera
image sets with `lfd.tasks.katana.images` (5 blocks + an untrained block + the empty cross, random
yaw and offset): one whose training images have lighting jitter and one whose training images are all
under the nominal lights; every test image has lighting jitter not seen in training. Then prints and
writes tables of

1. accuracy / reject rate against the number of eigen-images k (1..12) and the energy threshold,
2. accuracy against the number of training images per object (1, 2, 3, 5, 10),
3. the effect of training lighting (jittered vs nominal only), of the channels (shadow-invariant
   silhouette + chromaticity, the default, vs the grey object image) and of the object alignment step
   (off = the practical's plain grey + background subtraction, which needs views at every yaw),

all on the capture cross (the practical's set-up). Each model uses ``lfd train-pca``'s rejection
(one threshold per object, 2 x its largest training distance); ``experiments/recognition_seeds.py``
measures recognition at random table spots.

to data/experiments/pca_recognition/{tables.txt, accuracy.png, metrics.json}.

    python experiments/pca_recognition.py [--seed 0] [--per-object 10] [--width 320 --height 240]
"""

from __future__ import annotations

import argparse

import numpy as np

from lfd.io.image_sets import load_image_set
from lfd.io.metrics import write_metrics
from lfd.paths import default_data_dir
from lfd.perception.recognition import Preprocessing, Recognition
from lfd.tasks.katana.pca_training import TrainSettings


def collect(path, seed: int, per_object: int, jitter_train: bool, w: int, h: int):  # noqa: ANN001
    from lfd.tasks.katana.images import collect_images, load_katana_cell, plan_image_collection

    cell = load_katana_cell()
    plan = plan_image_collection(cell.model, images_per_object=per_object, test_per_object=5, unknown_images=10,
                                 empty_images=10, seed=seed, jitter_train=jitter_train, width=w, height=h)
    collect_images(plan, path, cell=cell)
    return load_image_set(path, require_complete=True)


def evaluate(s, prep: Preprocessing, *, energy: float = 0.85, k: int | None = None,  # noqa: ANN001
             per_object: int | None = None) -> tuple[float, float, int]:
    objs = s.object_names
    tr = s.mask("train", objs)
    if per_object is not None:
        keep = np.zeros(len(s), dtype=bool)
        for o in objs:
            keep[np.flatnonzero(tr & (s.labels == o))[:per_object]] = True
        tr = keep
    te, neg = s.mask("test", objs), s.mask("test", exclude=objs)
    d = TrainSettings()
    rec = Recognition.train(s.images[tr], s.labels[tr], s.background, prep=prep, energy=energy, n_components=k,
                            reject_factor=d.reject_factor, per_class=d.per_class, target_uv=s.view_uv[tr])
    acc = float(np.mean(np.array(rec.predict(s.images[te], s.view_uv[te]).names) == s.labels[te]))
    rej = float(np.mean(rec.predict(s.images[neg], s.view_uv[neg]).rejected))
    return acc, rej, rec.recognizer.n_components


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-object", type=int, default=10)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    args = ap.parse_args()
    out = default_data_dir() / "experiments" / "pca_recognition"
    out.mkdir(parents=True, exist_ok=True)
    sets = {j: collect(out / f"images_{'jitter' if j else 'nominal'}_train.h5", args.seed, args.per_object, j,
                       args.width, args.height) for j in (True, False)}
    s = sets[True]
    lines: list[str] = []
    n_test = int(s.mask("test", s.object_names).sum())
    metrics: dict = {"seed": args.seed, "per_object": args.per_object, "n_test": n_test}
    base = TrainSettings().prep

    lines.append("1. eigen-images k (training lighting jittered, aligned, chroma):\n   k  accuracy  reject")
    by_k = {}
    for k in (1, 2, 3, 4, 6, 8, 12):
        acc, rej, kk = evaluate(s, base, k=k)
        by_k[kk] = (acc, rej)
        lines.append(f"  {kk:2d}  {acc:8.1%}  {rej:6.1%}")
    lines.append("   energy  k  accuracy  reject")
    by_e = {}
    for e in (0.5, 0.7, 0.85, 0.9, 0.95, 0.99):
        acc, rej, kk = evaluate(s, base, energy=e)
        by_e[e] = (acc, rej, kk)
        lines.append(f"   {e:5.2f} {kk:3d}  {acc:8.1%}  {rej:6.1%}")
    lines.append("2. training images per object (energy 0.85):\n   n  accuracy  reject")
    by_n = {}
    for n in (1, 2, 3, 5, 10):
        if n > args.per_object:
            continue
        acc, rej, _ = evaluate(s, base, per_object=n) if n > 1 else evaluate(s, base, per_object=n, k=4)
        by_n[n] = (acc, rej)
        lines.append(f"  {n:2d}  {acc:8.1%}  {rej:6.1%}")
    lines.append("3. training lighting x preprocessing (test lighting always jittered, unseen):")
    variants = {"aligned chroma (default)": base, "aligned grey+table": Preprocessing(),
                "aligned, raw grey": Preprocessing(normalize="none"),
                "practical (grey, bg-sub, no align)": Preprocessing(align=False, normalize="none")}
    by_v = {}
    for jit, st in sets.items():
        for name, prep in variants.items():
            acc, rej, kk = evaluate(st, prep)
            by_v[f"{'jittered' if jit else 'nominal'} training / {name}"] = (acc, rej, kk)
            lines.append(f"   training {'jittered' if jit else 'nominal '}  {name:36s} k={kk:2d}  "
                         f"accuracy {acc:6.1%}  reject {rej:6.1%}")
    text = "\n".join(lines)
    print(text)
    (out / "tables.txt").write_text(text + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    ks = sorted(by_k)
    axes[0].plot(ks, [by_k[k][0] for k in ks], "o-", label="accuracy")
    axes[0].plot(ks, [by_k[k][1] for k in ks], "s--", label="reject rate (untrained + empty)")
    axes[0].set_xlabel("eigen-images k")
    axes[0].legend()
    ns = sorted(by_n)
    axes[1].plot(ns, [by_n[n][0] for n in ns], "o-", label="accuracy")
    axes[1].plot(ns, [by_n[n][1] for n in ns], "s--", label="reject rate")
    axes[1].set_xlabel("training images per object")
    axes[1].legend()
    fig.tight_layout()
    fig.savefig(out / "accuracy.png", dpi=110)
    metrics.update({"by_k": {str(k): {"accuracy": a, "reject_rate": r} for k, (a, r) in by_k.items()},
                    "by_energy": {str(e): {"accuracy": a, "reject_rate": r, "k": k} for e, (a, r, k) in by_e.items()},
                    "by_images_per_object": {str(n): {"accuracy": a, "reject_rate": r} for n, (a, r) in by_n.items()},
                    "by_variant": {v: {"accuracy": a, "reject_rate": r, "k": k} for v, (a, r, k) in by_v.items()}})
    write_metrics(out, metrics)
    print(f"-> {out}")


if __name__ == "__main__":
    main()
