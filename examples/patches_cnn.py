"""A small CNN on robot-centred height patches against travsim's MLP on the same trials and split.

    PYTHONPATH=build/python /usr/bin/python3 examples/patches_cnn.py [OUT_DIR] [--small] [--robot R] [--trials N]

The crawler paper and the Gazebo study report CNNs on heightmap patches (AUC 0.97 there); this runs
the comparison on travsim's own trials: one campaign of centre trials on a seeded mixed terrain, a
2 x 2 m patch (0.05 m) around each trial's start, rotated to its heading; a seeded 70/30 split; the
MLP trained by travsim on the training rows' features, the CNN (PyTorch, CPU) on their patches; both
scored on the same held-out rows. Needs python3-torch (scripts/setup-deps.sh --with-torch); without
it the example says so and exits 0. The ROC figure needs python3-matplotlib (installed with it).
"""
import csv
import os
import pathlib
import sys

import numpy as np

import travsim


def arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def auc(score, label):
    """Area under the ROC curve (the rank statistic, ties counted half)."""
    order = np.argsort(score, kind="mergesort")
    ranks = np.empty(len(score))
    ranks[order] = np.arange(1, len(score) + 1)
    for v in np.unique(score):  # average ranks of ties
        tie = score == v
        ranks[tie] = ranks[tie].mean()
    pos = label == 1
    n_pos, n_neg = pos.sum(), (~pos).sum()
    return float((ranks[pos].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg)) if n_pos and n_neg else float("nan")


def roc(score, label):
    order = np.argsort(-score, kind="mergesort")
    tp = np.cumsum(label[order] == 1) / max(1, (label == 1).sum())
    fp = np.cumsum(label[order] == 0) / max(1, (label == 0).sum())
    return np.concatenate([[0], fp]), np.concatenate([[0], tp])


def main():
    try:
        import torch
    except ImportError:
        print("patches_cnn: PyTorch is not installed (scripts/setup-deps.sh --with-torch installs python3-torch); skipping")
        return 0
    small = "--small" in sys.argv
    out = pathlib.Path(next((a for i, a in enumerate(sys.argv[1:], 1)
                             if not a.startswith("--") and sys.argv[i - 1] not in ("--robot", "--trials")), "out/patches_cnn"))
    robot = arg("--robot", "summit_xl")
    trials = int(arg("--trials", 200 if small else 2000))
    out.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(0)
    torch.set_num_threads(2)

    terrain = travsim.generate_terrain("mixed", (8, 8) if small else (20, 20), seed=1)
    travsim.save_terrain(terrain, str(out / "terrain.tif"))
    travsim.campaign(robot, str(out / "terrain.tif"), str(out / "campaign"), trials=trials, seed=1, threads=2,
                     resume=(out / "campaign" / "trials.sqlite").exists())
    travsim.patches(terrain, str(out / "campaign"), str(out / "patches"), size_m=(2.0, 2.0), resolution_m=0.05)
    x_img, labels = travsim.load_patches(str(out / "patches"))
    with open(out / "campaign" / "trials.csv") as fh:
        by_transition = {(r["row"], r["col"], r["dir"]): r for r in csv.DictReader(fh)}
    rows = [by_transition[k] for k in zip(labels["row"], labels["col"], labels["dir"])]
    keep = np.array([r["outcome"] != "sim_error" for r in rows])  # never learned from, as in travsim train
    x_img, rows = np.nan_to_num(x_img[keep]), [r for r, k in zip(rows, keep) if k]
    y = np.array([r["outcome"] == "success" for r in rows], dtype=np.int64)

    split = np.random.default_rng(7).permutation(len(rows))
    n_train = int(0.7 * len(rows))
    train, test = split[:n_train], split[n_train:]

    # travsim's MLP on the training rows' features (travsim train reads a trials.csv).
    with open(out / "train.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows[i] for i in train)
    mlp = travsim.train(str(out / "train.csv"), kind="mlp", repeats=2, seed=1)
    feature_columns = {"dir": [rows[i]["dir"] for i in test]}
    for name in travsim.features(travsim.generate_terrain("flat", (2, 2)), as_dataframe=False):
        if name not in ("row", "col", "dir", "valid", "x_m", "y_m"):
            feature_columns[name] = np.array([float(rows[i][name]) for i in test])
    p_mlp = mlp.predict(feature_columns)

    # The CNN on the same rows' patches.
    net = torch.nn.Sequential(
        torch.nn.Conv2d(1, 8, 5, padding=2), torch.nn.ReLU(), torch.nn.MaxPool2d(2),
        torch.nn.Conv2d(8, 16, 5, padding=2), torch.nn.ReLU(), torch.nn.MaxPool2d(2),
        torch.nn.Flatten(), torch.nn.Linear(16 * (x_img.shape[1] // 4) * (x_img.shape[2] // 4), 32), torch.nn.ReLU(),
        torch.nn.Linear(32, 1))
    xt = torch.tensor(x_img[:, None], dtype=torch.float32)
    yt = torch.tensor(y, dtype=torch.float32)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, weight_decay=1e-4)
    loss = torch.nn.BCEWithLogitsLoss()
    g = torch.Generator().manual_seed(0)
    for epoch in range(10 if small else 40):
        for batch in torch.randperm(len(train), generator=g).split(64):
            idx = torch.as_tensor(train)[batch]
            opt.zero_grad()
            loss(net(xt[idx]).squeeze(1), yt[idx]).backward()
            opt.step()
    with torch.no_grad():
        p_cnn = torch.sigmoid(net(xt[torch.as_tensor(test)]).squeeze(1)).numpy()

    y_test = y[test]
    line = (f"{robot}, {len(rows)} trials ({y.mean():.0%} success), held-out {len(test)}: "
            f"MLP accuracy {np.mean((p_mlp >= 0.5) == y_test):.3f} AUC {auc(p_mlp, y_test):.3f}; "
            f"CNN accuracy {np.mean((p_cnn >= 0.5) == y_test):.3f} AUC {auc(p_cnn, y_test):.3f}")
    print(line)
    (out / "result.txt").write_text(line + "\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("patches_cnn: matplotlib is not installed; no figure")
        return 0
    fig, ax = plt.subplots(figsize=(4.5, 4.5), dpi=100)
    for name, p in (("MLP on features", p_mlp), ("CNN on patches", p_cnn)):
        fx, fy = roc(np.asarray(p), y_test)
        ax.plot(fx, fy, label=f"{name} (AUC {auc(np.asarray(p), y_test):.3f})")
    ax.plot([0, 1], [0, 1], color="0.7", lw=0.8)
    ax.set_xlabel("false positive rate")
    ax.set_ylabel("true positive rate")
    ax.set_title(f"{robot}: held-out trials ({len(test)})")
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(out / "roc.png")
    print(f"wrote {out / 'roc.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
