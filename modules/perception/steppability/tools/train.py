#!/usr/bin/python3
"""Trains the steppability network (paper Sec. IV-B) on data written by quadpips_stepp_gen.

A compact DeepLabV3+-style network for the CPU: a light encoder of depthwise-separable
convolutions (output stride 8, the last stage dilated), atrous spatial pyramid pooling (--rates,
default 3, 6, 12, plus a 1x1 branch and image pooling; at stride 8 the widest rate spans most of a
160 x 120 frame, which a shape's whole-object label needs) and a decoder that fuses the stride-4
and stride-2 features. Input: depth, elevation above the camera along gravity, validity (the channels
make_step_input() builds in C++, steppability.cpp); output: logits of steppable, passable,
non-passable at the input resolution.

Split 80/10/10 by scene (frames of one scene never straddle two splits), seeded. Writes to --out:
steppability.onnx (opset 11, checked to load and agree in OpenCV DNN), loss.png, iou.png,
metrics.json (per-class IoU on each split and on --bench frames), split.json.

Run with Debian's /usr/bin/python3 (python3-torch 1.13, python3-onnx 1.12, python3-opencv, numpy):
  /usr/bin/python3 modules/perception/steppability/tools/train.py --data DIR --bench DIR --out DIR
"""
import argparse
import csv
import json
import os
import sys
import time

import cv2
import numpy as np

try:
    import torch
    import torch.nn as nn
    import torch.nn.functional as F
except ImportError:  # the smoke test skips on this exit code
    print("train.py: torch is not installed for " + sys.executable, file=sys.stderr)
    sys.exit(77)

CLASSES = ["steppable", "passable", "nonpassable"]
IGNORE = 255


# ----------------------------------------------------------------------------- data

def up_vector(qw, qx, qy, qz):
    """World up (z) in the camera frame: the third row of R(q), as in make_step_input()."""
    return np.array([2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy)],
                    dtype=np.float32)


def make_input(depth_m, fx, fy, cx, cy, up):
    """The network input, as make_step_input() builds it in C++: depth, elevation, validity, n_up."""
    h, w = depth_m.shape
    u = np.arange(w, dtype=np.float32)[None, :]
    v = np.arange(h, dtype=np.float32)[:, None]
    rx = (u - np.float32(cx)) / np.float32(fx)
    ry = (v - np.float32(cy)) / np.float32(fy)
    valid = depth_m > 0
    z = np.where(valid, depth_m, 0).astype(np.float32)
    x = np.zeros((4, h, w), np.float32)
    x[0] = z
    x[1] = z * (up[0] * rx + up[1] * ry + up[2])
    x[2] = valid.astype(np.float32)
    # Normal from central differences of the back-projected points, turned toward the camera.
    P = np.stack([rx * z, ry * z, np.broadcast_to(z, (h, w))], -1)
    du = P[1:-1, 2:] - P[1:-1, :-2]
    dv = P[2:, 1:-1] - P[:-2, 1:-1]
    n = np.cross(du, dv)
    length = np.linalg.norm(n, axis=-1)
    flip = (n * P[1:-1, 1:-1]).sum(-1) > 0
    n[flip] = -n[flip]
    ok = valid[1:-1, 1:-1] & valid[1:-1, 2:] & valid[1:-1, :-2] & valid[2:, 1:-1] & valid[:-2, 1:-1] & (length > 0)
    nup = (n @ up.astype(np.float32)) / np.maximum(length, 1e-30)
    x[3, 1:-1, 1:-1] = np.where(ok, nup, 0)
    return x


def load_set(root, max_frames=0):
    rows = list(csv.DictReader(open(os.path.join(root, "manifest.csv"))))
    if max_frames > 0:
        rows = rows[:max_frames]
    xs, ys, scenes = [], [], []
    for r in rows:
        d = cv2.imread(os.path.join(root, r["depth"]), cv2.IMREAD_UNCHANGED)
        lab = cv2.imread(os.path.join(root, r["label"]), cv2.IMREAD_UNCHANGED)
        if d is None or lab is None:
            raise SystemExit("train.py: cannot read frame %s of %s" % (r["index"], root))
        depth = d.astype(np.float32) * np.float32(0.001)
        up = up_vector(*(float(r[k]) for k in ("qw", "qx", "qy", "qz")))
        xs.append(make_input(depth, float(r["fx"]), float(r["fy"]), float(r["cx"]), float(r["cy"]), up))
        y = lab.astype(np.int64) - 1
        y[(lab == 0) | (lab > 3) | (d == 0)] = IGNORE
        ys.append(y.astype(np.uint8))
        scenes.append(r["scene"])
    return np.stack(xs), np.stack(ys), scenes, rows


def split_by_scene(scenes, seed):
    names = sorted(set(scenes))
    rng = np.random.RandomState(seed)
    order = rng.permutation(len(names))
    n = len(names)
    n_train, n_val = int(round(0.8 * n)), int(round(0.1 * n))
    part = {}
    for rank, i in enumerate(order):
        part[names[i]] = "train" if rank < n_train else ("val" if rank < n_train + n_val else "test")
    idx = {"train": [], "val": [], "test": []}
    for i, s in enumerate(scenes):
        idx[part[s]].append(i)
    return idx


# ----------------------------------------------------------------------------- network

class DSConv(nn.Sequential):
    """Depthwise 3x3 (dilated) + pointwise 1x1, each with batch norm and ReLU."""

    def __init__(self, cin, cout, stride=1, dilation=1):
        super().__init__(
            nn.Conv2d(cin, cin, 3, stride, padding=dilation, dilation=dilation, groups=cin, bias=False),
            nn.BatchNorm2d(cin), nn.ReLU(inplace=True),
            nn.Conv2d(cin, cout, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


def conv_bn(cin, cout, k=1, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, k, stride, padding=k // 2, bias=False), nn.BatchNorm2d(cout),
                         nn.ReLU(inplace=True))


class StepNet(nn.Module):
    def __init__(self, height, width, width_mult=2.0, rates=(3, 6, 12)):
        super().__init__()
        c = [int(round(k * width_mult)) for k in (16, 32, 64, 96)]
        a = c[2]
        self.h, self.w = height, width
        self.stem = conv_bn(4, c[0], 3, 2)                                # 1/2
        self.enc1 = nn.Sequential(DSConv(c[0], c[1], 2), DSConv(c[1], c[1]))  # 1/4: low-level
        self.enc2 = nn.Sequential(DSConv(c[1], c[2], 2), DSConv(c[2], c[2]))  # 1/8
        self.enc3 = nn.Sequential(DSConv(c[2], c[3], 1, 2), DSConv(c[3], c[3], 1, 2))  # 1/8, dilated
        # ASPP
        self.aspp = nn.ModuleList([conv_bn(c[3], a)] + [DSConv(c[3], a, 1, r) for r in rates])
        self.pool = nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Conv2d(c[3], a, 1), nn.ReLU(inplace=True))
        self.project = conv_bn(5 * a, a)
        # Decoder: stride 4, then stride 2.
        self.low4 = conv_bn(c[1], 24)
        self.dec4 = nn.Sequential(DSConv(a + 24, 48), DSConv(48, 48))
        self.low2 = conv_bn(c[0], 12)
        self.dec2 = DSConv(48 + 12, 32)
        self.head = nn.Conv2d(32, len(CLASSES), 1)

    def forward(self, x):
        h8, w8 = self.h // 8, self.w // 8
        s2 = self.stem(x)
        s4 = self.enc1(s2)
        s8 = self.enc3(self.enc2(s4))
        branches = [b(s8) for b in self.aspp]
        branches.append(F.interpolate(self.pool(s8), size=(h8, w8), mode="nearest"))
        y = self.project(torch.cat(branches, 1))
        y = F.interpolate(y, scale_factor=2.0, mode="bilinear", align_corners=False)
        y = self.dec4(torch.cat([y, self.low4(s4)], 1))
        y = F.interpolate(y, scale_factor=2.0, mode="bilinear", align_corners=False)
        y = self.dec2(torch.cat([y, self.low2(s2)], 1))
        y = self.head(y)
        return F.interpolate(y, scale_factor=2.0, mode="bilinear", align_corners=False)


# ----------------------------------------------------------------------------- metrics, plots

def confusion(pred, target):
    m = target != IGNORE
    k = len(CLASSES)
    return np.bincount(target[m] * k + pred[m], minlength=k * k).reshape(k, k)


def iou_of(conf):
    inter = np.diag(conf).astype(np.float64)
    union = conf.sum(0) + conf.sum(1) - np.diag(conf)
    iou = np.where(union > 0, inter / np.maximum(union, 1), np.nan)
    return {CLASSES[i]: (None if np.isnan(iou[i]) else float(iou[i])) for i in range(len(CLASSES))}, \
        float(np.nanmean(iou))


def evaluate(model, x, y, batch=32):
    model.eval()
    conf = np.zeros((len(CLASSES), len(CLASSES)), np.int64)
    loss_sum, n = 0.0, 0
    with torch.no_grad():
        for i in range(0, len(x), batch):
            xb = torch.from_numpy(x[i:i + batch])
            yb = torch.from_numpy(y[i:i + batch].astype(np.int64))
            out = model(xb)
            if (yb != IGNORE).any():
                loss_sum += float(F.cross_entropy(out, yb, ignore_index=IGNORE)) * len(xb)
                n += len(xb)
            conf += confusion(out.argmax(1).numpy().ravel(), yb.numpy().ravel())
    per, miou = iou_of(conf)
    return loss_sum / max(n, 1), per, miou


def plot(path, title, series, ylabel, xs, xlabel):
    """Line plot with cv2 (no matplotlib here): series = {name: [values at xs]}."""
    W, H, L, R, T, B = 720, 440, 70, 20, 40, 50
    img = np.full((H, W, 3), 255, np.uint8)
    vals = [v for s in series.values() for v in s if v is not None]
    if not vals:
        return
    lo, hi = min(vals), max(vals)
    if hi - lo < 1e-9:
        hi = lo + 1.0
    n = max(len(s) for s in series.values())
    cv2.rectangle(img, (L, T), (W - R, H - B), (0, 0, 0), 1)
    for k in range(6):
        yv = lo + (hi - lo) * k / 5
        py = int(H - B - (H - B - T) * k / 5)
        cv2.line(img, (L - 4, py), (L, py), (0, 0, 0), 1)
        cv2.putText(img, "%.3g" % yv, (4, py + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    for k in range(0, n, max(1, n // 10)):
        px = int(L + (W - L - R) * k / max(n - 1, 1))
        cv2.putText(img, str(xs[k]), (px - 10, H - B + 16), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1,
                    cv2.LINE_AA)
    cv2.putText(img, title, (L, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, xlabel, (W // 2 - 60, H - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, ylabel, (4, T - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    colours = [(200, 60, 0), (0, 140, 0), (0, 0, 220), (160, 0, 160), (0, 150, 200), (90, 90, 90)]
    for j, (name, s) in enumerate(series.items()):
        pts = [(int(L + (W - L - R) * k / max(n - 1, 1)), int(H - B - (H - B - T) * (v - lo) / (hi - lo)))
               for k, v in enumerate(s) if v is not None]
        col = colours[j % len(colours)]
        if len(pts) > 1:
            cv2.polylines(img, [np.array(pts, np.int32)], False, col, 2, cv2.LINE_AA)
        elif pts:
            cv2.circle(img, pts[0], 3, col, -1)
        cv2.putText(img, name, (W - R - 170, T + 20 + 18 * j), cv2.FONT_HERSHEY_SIMPLEX, 0.45, col, 1, cv2.LINE_AA)
    cv2.imwrite(path, img)


# ----------------------------------------------------------------------------- main

def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", required=True, help="quadpips_stepp_gen output (manifest.csv)")
    p.add_argument("--bench", default="", help="benchmark-world frames to evaluate on (optional)")
    p.add_argument("--out", required=True)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--iters", type=int, default=1500, help="training iterations")
    p.add_argument("--eval-every", type=int, default=100, help="iterations between validation points")
    p.add_argument("--eval-frames", type=int, default=120, help="validation frames per curve point")
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--crop", type=int, nargs=2, default=[120, 160], metavar=("H", "W"),
                   help="random training crops (multiples of 8); whole frames by default: image pooling and "
                        "the widest atrous rate see the whole frame, as at inference")
    p.add_argument("--lr", type=float, default=4e-3)
    p.add_argument("--width-mult", type=float, default=2.0, help="channel multiplier (16, 32, 64, 96 at 1)")
    p.add_argument("--rates", type=int, nargs=3, default=[3, 6, 12], help="ASPP atrous rates (stride-8 pixels)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (1: no OpenMP spinning on a busy CPU)")
    p.add_argument("--init", default="", help="start from these weights (a steppability.pt of an earlier run)")
    p.add_argument("--max-frames", type=int, default=0, help="use the first N frames only (smoke test)")
    a = p.parse_args()

    os.makedirs(a.out, exist_ok=True)
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    np.random.seed(a.seed)
    torch.use_deterministic_algorithms(True, warn_only=True)

    x, y, scenes, rows = load_set(a.data, a.max_frames)
    split = split_by_scene(scenes, a.seed)
    for k in ("val", "test"):
        if not split[k]:  # tiny sets (smoke test): evaluate on the training frames
            split[k] = split["train"]
    json.dump({k: [int(rows[i]["index"]) for i in v] for k, v in split.items()}, open(os.path.join(a.out, "split.json"), "w"))
    xt, yt = x[split["train"]], y[split["train"]]
    H, W = x.shape[2], x.shape[3]
    print("frames: %d train, %d val, %d test (%dx%d)" % (len(split["train"]), len(split["val"]), len(split["test"]), W, H))

    # Class weights ~ frequency^-1/2 (steppable floor dominates every frame).
    freq = np.bincount(yt[yt != IGNORE].ravel().astype(np.int64), minlength=len(CLASSES)).astype(np.float64) + 1.0
    weight = torch.tensor((freq / freq.sum()) ** -0.5 / ((freq / freq.sum()) ** -0.5).mean(), dtype=torch.float32)
    print("class weights", weight.numpy().round(3).tolist())

    ch, cw = min(a.crop[0], H), min(a.crop[1], W)
    model = StepNet(ch, cw, a.width_mult, tuple(a.rates))
    if a.init:
        model.load_state_dict(torch.load(a.init))
        print("initialised from " + a.init)
    n_params = sum(q.numel() for q in model.parameters())
    print("parameters: %d" % n_params)
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=a.lr, total_steps=max(a.iters, 1), pct_start=0.15)
    gen = np.random.RandomState(a.seed + 1)
    full = StepNet(H, W, a.width_mult, tuple(a.rates))  # the same weights at the full input size (pooling size differs)
    val_idx = split["val"][:a.eval_frames] if a.eval_frames > 0 else split["val"]

    hist = {"iteration": [], "train_loss": [], "val_loss": [], "val_miou": [], "val_iou": []}
    t0 = time.time()
    loss_sum, n_loss = 0.0, 0
    for it in range(1, a.iters + 1):
        model.train()
        idx = gen.randint(0, len(xt), a.batch)
        oy = gen.randint(0, H - ch + 1, a.batch)
        ox = gen.randint(0, W - cw + 1, a.batch)
        xb = np.stack([xt[i, :, r:r + ch, c:c + cw] for i, r, c in zip(idx, oy, ox)])
        yb = np.stack([yt[i, r:r + ch, c:c + cw] for i, r, c in zip(idx, oy, ox)])
        flip = gen.rand(a.batch) < 0.5  # mirror images: the scenes are mirror-symmetric in law
        xb[flip] = xb[flip][..., ::-1]
        yb[flip] = yb[flip][..., ::-1]
        out = model(torch.from_numpy(np.ascontiguousarray(xb)))
        loss = F.cross_entropy(out, torch.from_numpy(yb.astype(np.int64)), weight=weight, ignore_index=IGNORE)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        loss_sum += float(loss)
        n_loss += 1
        if it % a.eval_every == 0 or it == a.iters:
            full.load_state_dict(model.state_dict())
            vl, per, miou = evaluate(full, x[val_idx], y[val_idx])
            hist["iteration"].append(it)
            hist["train_loss"].append(loss_sum / max(n_loss, 1))
            hist["val_loss"].append(vl)
            hist["val_miou"].append(miou)
            hist["val_iou"].append(per)
            loss_sum, n_loss = 0.0, 0
            print("iter %d  train loss %.4f  val loss %.4f  val mIoU %.4f  %s  (%.0f s)" %
                  (it, hist["train_loss"][-1], vl, miou, {k: round(v or 0, 3) for k, v in per.items()},
                   time.time() - t0), flush=True)
    train_s = time.time() - t0
    full.load_state_dict(model.state_dict())  # the trained weights at the full input size (also with --iters 0)
    model = full

    plot(os.path.join(a.out, "loss.png"), "steppability: cross-entropy", {"train": hist["train_loss"], "val": hist["val_loss"]}, "loss",
         hist["iteration"], "iteration")
    iou_series = {"val mIoU": hist["val_miou"]}
    for c in CLASSES:
        iou_series["val " + c] = [h[c] for h in hist["val_iou"]]
    plot(os.path.join(a.out, "iou.png"), "steppability: validation IoU", iou_series, "IoU", hist["iteration"],
         "iteration")

    metrics = {"seed": a.seed, "iterations": a.iters, "eval_every": a.eval_every, "train_seconds": round(train_s, 1),
               "width_mult": a.width_mult, "rates": list(a.rates), "crop": [ch, cw], "batch": a.batch, "lr": a.lr,
               "parameters": n_params, "input": [W, H], "history": hist}
    for k in ("train", "val", "test"):
        _, per, miou = evaluate(model, x[split[k]], y[split[k]])
        metrics[k] = {"iou": per, "miou": miou, "frames": len(split[k])}
    if a.bench:
        xb, yb, _, _ = load_set(a.bench)
        _, per, miou = evaluate(model, xb, yb)
        metrics["bench"] = {"iou": per, "miou": miou, "frames": len(xb)}
    torch.save(model.state_dict(), os.path.join(a.out, "steppability.pt"))

    # ONNX export (opset 11, fixed input size) and the check that OpenCV DNN agrees.
    model.eval()
    onnx_path = os.path.join(a.out, "steppability.onnx")
    dummy = torch.from_numpy(x[:1])
    torch.onnx.export(model, dummy, onnx_path, opset_version=11, input_names=["input"], output_names=["logits"],
                      do_constant_folding=True)
    import onnx
    onnx.checker.check_model(onnx.load(onnx_path))
    net = cv2.dnn.readNetFromONNX(onnx_path)
    net.setPreferableBackend(cv2.dnn.DNN_BACKEND_OPENCV)
    net.setPreferableTarget(cv2.dnn.DNN_TARGET_CPU)
    sample = x[split["test"][:4]]
    with torch.no_grad():
        ref = model(torch.from_numpy(sample)).numpy()
    net.setInput(sample)
    got = net.forward()
    metrics["onnx_max_abs_diff"] = float(np.abs(got - ref).max())
    metrics["onnx_argmax_agreement"] = float((got.argmax(1) == ref.argmax(1)).mean())
    metrics["onnx_bytes"] = os.path.getsize(onnx_path)
    json.dump(metrics, open(os.path.join(a.out, "metrics.json"), "w"), indent=1)
    summary = {k: metrics[k] for k in ("train", "val", "test", "bench") if k in metrics}
    print(json.dumps(summary, indent=1))
    print("onnx: %s, %d bytes, OpenCV DNN max |diff| %.2e, argmax agreement %.5f; trained %.0f s" %
          (onnx_path, metrics["onnx_bytes"], metrics["onnx_max_abs_diff"], metrics["onnx_argmax_agreement"], train_s))
    if metrics["onnx_max_abs_diff"] > 1e-3:
        print("train.py: OpenCV DNN disagrees with torch", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
