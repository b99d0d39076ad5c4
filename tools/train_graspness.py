#!/usr/bin/python3
"""Trains ngf's view-graspness network and exports it to ONNX (issue 12, DESIGN §5).

Data: the folders `ngf dataset` writes (scene_NNNN/{inputs,graspness,mask}.npy). Input contract:
the 5 channel-first float32 planes of graspness/model_input.h (depth m, height above the table m,
camera-frame normal xyz), 0 where the sensor has no depth. Output: 1 x 2 x H x W, channel 0 the
view graspness in [0, 1] (GSNet's per-view min-max normalised target), channel 1 the objectness
probability. Any H, W work; the C++ side pads to a multiple of 4 and crops.

Losses (GSNet's first stage, models/loss.py): cross-entropy of objectness on every pixel with
depth + 10 x smooth-L1 of graspness on object pixels. Augmentation: mirror about the image's
vertical axis (x of the normal flips sign), as GSNet mirrors x.
Training windows: random 88 x 160 crops of every view of every resolution given; validation on
whole views.

Usage (CPU, Debian's python3-torch; 2 cores take about an hour):
  /usr/bin/python3 tools/train_graspness.py --train DATA_320 DATA_160 --val VAL_DIRS... \
      --out models/graspness_fcn.onnx --minutes 60
Deterministic for a fixed --seed and thread count.
"""
import argparse
import glob
import json
import os
import sys
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

CHANNELS = 5
# Fixed input scaling (folded into the first convolution at export, so the ONNX file takes the
# raw contract channels): depth ~0.3-0.8 m, height 0-0.25 m, normals unit.
INPUT_SCALE = [2.0, 8.0, 1.0, 1.0, 1.0]
GRASPNESS_THRESHOLD = 0.1


def conv(cin, cout, stride=1):
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride=stride, padding=1, bias=False),
        nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class GraspnessFcn(nn.Module):
    """A small U-Net: full, 1/2 and 1/4 resolution, transposed-convolution upsampling, skips."""

    def __init__(self, w=(8, 16, 32)):
        super().__init__()
        self.register_buffer("in_scale", torch.tensor(INPUT_SCALE).view(1, CHANNELS, 1, 1))
        self.e0 = nn.Sequential(conv(CHANNELS, w[0]), conv(w[0], w[0]))
        self.e1 = nn.Sequential(conv(w[0], w[1], 2), conv(w[1], w[1]))
        self.e2 = nn.Sequential(conv(w[1], w[2], 2), conv(w[2], w[2]), conv(w[2], w[2]))
        self.u1 = nn.ConvTranspose2d(w[2], w[1], 2, stride=2)
        self.d1 = conv(2 * w[1], w[1])
        self.u0 = nn.ConvTranspose2d(w[1], w[0], 2, stride=2)
        self.d0 = conv(2 * w[0], w[0])
        self.head = nn.Conv2d(w[0], 3, 1)  # graspness logit, objectness logits (2 classes)
        self.scaled_input = True

    def forward_logits(self, x):
        if self.scaled_input:
            x = x * self.in_scale
        f0 = self.e0(x)
        f1 = self.e1(f0)
        f2 = self.e2(f1)
        g1 = self.d1(torch.cat([self.u1(f2), f1], 1))
        g0 = self.d0(torch.cat([self.u0(g1), f0], 1))
        return self.head(g0)

    def forward(self, x):
        """The exported contract: graspness and objectness probabilities, 1 x 2 x H x W."""
        y = self.forward_logits(x)
        graspness = torch.sigmoid(y[:, 0:1])
        objectness = torch.sigmoid(y[:, 2:3] - y[:, 1:2])  # softmax of the two classes
        return torch.cat([graspness, objectness], 1)


def scene_folders(spec):
    """The complete scene folders of DIR or DIR:FIRST-LAST (scene ids, inclusive)."""
    d, _, ids = spec.partition(":")
    lo, hi = (int(v) for v in ids.split("-")) if ids else (0, 10**9)
    for scene in sorted(glob.glob(os.path.join(d, "scene_*"))):
        sid = int(os.path.basename(scene)[len("scene_"):])
        if lo <= sid <= hi and os.path.exists(os.path.join(scene, "done")):
            yield scene


def load_split(specs, max_views_per_scene=None):
    """Stacks the scenes of `specs` (DIR[:FIRST-LAST]); a list of (x, g, m) per resolution."""
    groups = {}
    for spec in specs:
        for scene in scene_folders(spec):
            x = np.load(os.path.join(scene, "inputs.npy"))
            g = np.load(os.path.join(scene, "graspness.npy"))
            m = np.load(os.path.join(scene, "mask.npy"))
            if max_views_per_scene:
                x, g, m = x[:max_views_per_scene], g[:max_views_per_scene], m[:max_views_per_scene]
            key = x.shape[2:]
            groups.setdefault(key, []).append((x, g, m))
    out = []
    for key, items in groups.items():
        out.append((np.concatenate([i[0] for i in items]), np.concatenate([i[1] for i in items]),
                    np.concatenate([i[2] for i in items])))
    return out


def crop4(a):
    h, w = a.shape[-2] // 4 * 4, a.shape[-1] // 4 * 4
    return a[..., :h, :w]


def loss_fn(logits, x, g, m, graspness_everywhere=False):
    valid = (x[:, 0] > 0).float()
    obj_logits = logits[:, 1:3]
    ce = F.cross_entropy(obj_logits, m.long(), reduction="none")
    ce = (ce * valid).sum() / valid.sum().clamp(min=1)
    # GSNet regresses graspness on object points only; --graspness_everywhere also on the rest
    # (target 0 off objects), so that the graspness channel alone ranks pixels.
    obj = valid if graspness_everywhere else m.float() * valid
    pred = torch.sigmoid(logits[:, 0])
    sl1 = F.smooth_l1_loss(pred, g, reduction="none")
    sl1 = (sl1 * obj).sum() / obj.sum().clamp(min=1)
    return ce + 10.0 * sl1, ce.item(), sl1.item()


OBJECTNESS_THRESHOLD = [0.5]  # set from --objectness_threshold


def predict(model, x):
    """Graspness as the C++ model reports it: graspness where objectness >= T and depth > 0."""
    with torch.no_grad():
        y = model(torch.from_numpy(crop4(x)))
    g = (y[:, 0] * (y[:, 1] >= OBJECTNESS_THRESHOLD[0]).float() *
         (torch.from_numpy(crop4(x))[:, 0] > 0).float())
    return g.numpy()


def auroc(scores, labels):
    """Area under the ROC curve by the rank statistic (ties get their mean rank)."""
    pos = int(labels.sum())
    neg = labels.size - pos
    if pos == 0 or neg == 0:
        return float("nan")
    order = np.argsort(scores, kind="mergesort")
    s = scores[order]
    starts = np.flatnonzero(np.r_[True, s[1:] != s[:-1]])
    ends = np.r_[starts[1:], len(s)]  # one past each run of equal scores
    mean_rank = 0.5 * (starts + 1 + ends)  # 1-based ranks starts+1 .. ends
    ranks = np.empty(len(s))
    ranks[order] = np.repeat(mean_rank, ends - starts)
    return float((ranks[labels].sum() - pos * (pos + 1) / 2) / (pos * neg))


def evaluate(model, split, batch=16):
    model.eval()
    errs, preds, gts = [], [], []
    for x, g, _ in split:
        for i in range(0, len(x), batch):
            xb = x[i:i + batch]
            p = predict(model, xb)
            gt = crop4(g[i:i + batch])
            valid = crop4(xb)[:, 0] > 0
            errs.append(np.abs(p - gt)[valid])
            preds.append(p[valid])
            gts.append(gt[valid])
    e, p, t = np.concatenate(errs), np.concatenate(preds), np.concatenate(gts)
    sub = slice(None, None, max(1, len(p) // 2000000))  # AUROC on at most ~2 M pixels
    return {"mae": float(e.mean()), "auroc": auroc(p[sub].astype(np.float64),
                                                   t[sub] > GRASPNESS_THRESHOLD),
            "pixels": int(len(e))}


def batches(split, batch, crop, rng):
    """Random batches of `crop` (H, W) windows of every view, randomly mirrored."""
    index = [(k, i) for k, sp in enumerate(split) for i in range(len(sp[0]))]
    order = rng.permutation(len(index))
    for start in range(0, len(order), batch):
        xs, gs, ms = [], [], []
        for j in order[start:start + batch]:
            k, i = index[j]
            x, g, m = split[k]
            r = rng.integers(0, x.shape[2] - crop[0] + 1)
            c = rng.integers(0, x.shape[3] - crop[1] + 1)
            win = (slice(r, r + crop[0]), slice(c, c + crop[1]))
            xs.append(x[i][:, win[0], win[1]])
            gs.append(g[i][win])
            ms.append(m[i][win])
        x, g, m = np.stack(xs), np.stack(gs), np.stack(ms)
        if rng.random() < 0.5:
            x = x[..., ::-1].copy()
            x[:, 2] = -x[:, 2]
            g, m = g[..., ::-1].copy(), m[..., ::-1].copy()
        yield torch.from_numpy(x), torch.from_numpy(g), torch.from_numpy(m)


def export(model, path, opset):
    """Folds the input scaling into the first convolution and writes the ONNX file."""
    model.eval()
    first = model.e0[0][0]
    with torch.no_grad():
        first.weight.mul_(model.in_scale.view(1, CHANNELS, 1, 1))
    model.scaled_input = False
    dummy = torch.zeros(1, CHANNELS, 180, 320)
    torch.onnx.export(model, dummy, path + ".tmp", opset_version=opset, input_names=["input"],
                      output_names=["graspness"], do_constant_folding=True,
                      dynamic_axes={"input": {2: "height", 3: "width"},
                                    "graspness": {2: "height", 3: "width"}})
    os.replace(path + ".tmp", path)


def write_fixture(model, split, path):
    """A small input and the PyTorch output, for the C++ equality test (tests/data)."""
    x = crop4(split[0][0][:1])[:, :, :48, :64].copy()  # 1 x 5 x 48 x 64 crop of a real view
    with torch.no_grad():
        y = model(torch.from_numpy(x)).numpy()
    np.save(path + "_input.npy", x.astype(np.float32))
    np.save(path + "_output.npy", y.astype(np.float32))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--train", nargs="+", required=True,
                    help="ngf dataset folders DIR[:FIRST-LAST] (scene ids) to train on")
    ap.add_argument("--val", nargs="+", required=True,
                    help="NAME=SPEC[,SPEC...] validation splits, e.g. similar=data_320:130-139")
    ap.add_argument("--out", required=True, help="ONNX file to write")
    ap.add_argument("--minutes", type=float, default=60.0, help="training time budget")
    ap.add_argument("--epochs", type=int, default=40)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--crop_h", type=int, default=88, help="training window height (multiple of 4)")
    ap.add_argument("--crop_w", type=int, default=160, help="training window width (multiple of 4)")
    ap.add_argument("--val_views", type=int, default=4, help="views per validation scene")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--opset", type=int, default=11)
    ap.add_argument("--fixture", help="prefix of the fixture NPY files to write")
    ap.add_argument("--select", choices=["mae", "auroc"], default="auroc",
                    help="the validation figure that picks the epoch kept")
    ap.add_argument("--init", help="a state dict (.pt) written by an earlier run to start from")
    ap.add_argument("--graspness_everywhere", action="store_true",
                    help="graspness loss on every pixel with depth, not only on objects")
    ap.add_argument("--objectness_threshold", type=float, default=0.5,
                    help="validation: graspness counts where objectness >= this (0: everywhere)")
    args = ap.parse_args()

    OBJECTNESS_THRESHOLD[0] = args.objectness_threshold
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    t0 = time.time()
    train = load_split(args.train)
    val = {}
    for spec in args.val:
        name, dirs = spec.split("=", 1)
        val[name] = load_split(dirs.split(","), args.val_views)
    n_train = sum(len(s[0]) for s in train)
    print(f"train views {n_train} in {[s[0].shape[2:] for s in train]}; val "
          f"{ {k: sum(len(s[0]) for s in v) for k, v in val.items()} }; load {time.time()-t0:.0f} s",
          flush=True)
    model = GraspnessFcn()
    if args.init:
        model.load_state_dict(torch.load(args.init))
    opt = torch.optim.Adam(model.parameters(), lr=args.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=args.epochs)
    best, best_state, history = None, None, []
    t_train = time.time()
    for epoch in range(args.epochs):
        model.train()
        tot, n = 0.0, 0
        for x, g, m in batches(train, args.batch, (args.crop_h, args.crop_w), rng):
            loss, _, _ = loss_fn(model.forward_logits(x), x, g, m, args.graspness_everywhere)
            opt.zero_grad()
            loss.backward()
            opt.step()
            tot += loss.item() * len(x)
            n += len(x)
        sched.step()
        metrics = {name: evaluate(model, s) for name, s in val.items()}
        # Lower is better: the mean MAE, or 1 - the mean AUROC (--select auroc).
        if args.select == "auroc":
            score = 1.0 - np.mean([v["auroc"] for v in metrics.values()])
        else:
            score = np.mean([v["mae"] for v in metrics.values()])
        history.append({"epoch": epoch + 1, "loss": tot / n, "val": metrics,
                        "minutes": (time.time() - t_train) / 60})
        print(json.dumps(history[-1]), flush=True)
        if best is None or score < best:
            best = score
            best_state = {k: v.clone() for k, v in model.state_dict().items()}
        if (time.time() - t_train) / 60 * (epoch + 2) / (epoch + 1) > args.minutes:
            break
    model.load_state_dict(best_state)
    torch.save(best_state, os.path.splitext(args.out)[0] + ".pt")  # for --init; not shipped
    final = {name: evaluate(model, s) for name, s in val.items()}
    export(model, args.out, args.opset)
    if args.fixture:
        write_fixture(model, train, args.fixture)
    summary = {"epochs_run": len(history), "train_views": n_train,
               "train_minutes": (time.time() - t_train) / 60, "threads": args.threads,
               "best_val": final, "history": history, "opset": args.opset}
    with open(os.path.splitext(args.out)[0] + "_training.json", "w") as f:
        json.dump(summary, f, indent=1)
    print(json.dumps({"best_val": final}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
