#!/usr/bin/python3
"""Train the paper's forecaster in PyTorch on a tracks CSV and export it as ONNX for trajcast.

Reads the tracks CSV (formats/README.md), cuts windows of beta = 50 frames from every gap-free run
as `trajcast train` does (alpha = 25 observed, 25 to predict; a window every --stride frames;
tracks flagged failed skipped), normalises relative to the last observed position with the
training windows' statistics, trains the paper's network (linear 1-D convolutions of kernel 3, a
global max pool over time, dense layers; narrower than the paper's 24..1024 unless --paper) for a
few epochs with Adam on the MSE, and writes OUT/model.onnx with torch.onnx.export and the
trajcast.* metadata keys (docs/ONNX.md) inside it. PyTorch only: the metadata_props entries are
appended to the protobuf bytes (a message followed by more of its fields is the merged message).

Then:  trajcast import onnx --model OUT/model.onnx --out OUT/model.tcm   (README.md beside this)
"""
import argparse
import csv
import hashlib
import io
import json
import os
import random

import torch

ALPHA, BETA = 25, 50


def read_runs(path):
    """Gap-free runs of each track: lists of (cx, cy), in frame order."""
    tracks = {}
    with open(path, newline="", encoding="utf-8-sig") as f:
        rows = csv.DictReader(line for line in f if line.strip() and not line.startswith("#"))
        for r in rows:
            if r.get("failed", "0").strip() == "1":
                continue
            key = (r["sequence"], r["track_id"])
            tracks.setdefault(key, []).append((int(r["frame"]), float(r["cx"]), float(r["cy"])))
    runs = []
    for key, obs in sorted(tracks.items()):
        obs.sort()
        run = [obs[0]]
        for o in obs[1:]:
            if o[0] != run[-1][0] + 1:
                runs.append((key, run))
                run = []
            run.append(o)
        runs.append((key, run))
    return [(key, [(x, y) for _, x, y in run]) for key, run in runs if len(run) >= BETA]


def cut_windows(runs, stride):
    """Windows [n][BETA][2] and the track each came from."""
    windows, keys = [], []
    for key, run in runs:
        for start in range(0, len(run) - BETA + 1, stride):
            windows.append(run[start:start + BETA])
            keys.append(key)
    return torch.tensor(windows, dtype=torch.float64), keys


class PaperNet(torch.nn.Module):
    """Conv1d stack (kernel 3, same padding, linear), max over time, dense layers, a linear head."""

    def __init__(self, filters, dense, horizon):
        super().__init__()
        layers, c = [], 2
        for f in filters:
            layers.append(torch.nn.Conv1d(c, f, 3, padding=1))
            c = f
        self.convs = torch.nn.Sequential(*layers)
        widths = [c] + dense
        self.dense = torch.nn.Sequential(*[torch.nn.Linear(a, b) for a, b in zip(widths, widths[1:])])
        self.head = torch.nn.Linear(widths[-1], 2 * horizon)

    def forward(self, x):  # x [batch, 2, ALPHA] normalised -> [batch, 2 * horizon] normalised
        x = self.convs(x)
        x = torch.nn.functional.max_pool1d(x, ALPHA).flatten(1)
        return self.head(self.dense(x))


def varint(n):
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)


def metadata_props(meta):
    """ModelProto.metadata_props (field 14) entries, StringStringEntryProto {key = 1, value = 2};
    every value as JSON text (a string quoted, so a hash of digits stays a string)."""
    out = bytearray()
    for k, v in meta.items():
        kb = k.encode()
        vb = json.dumps(v).encode()
        entry = b"\x0a" + varint(len(kb)) + kb + b"\x12" + varint(len(vb)) + vb
        out += b"\x72" + varint(len(entry)) + entry
    return bytes(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tracks", required=True, help="tracks CSV (trajcast synth writes DIR/truth.csv)")
    ap.add_argument("--out", required=True, help="folder for model.onnx")
    ap.add_argument("--epochs", type=int, default=8)
    ap.add_argument("--stride", type=int, default=5, help="frames between window starts")
    ap.add_argument("--opset", type=int, default=17)
    ap.add_argument("--paper", action="store_true", help="the paper's widths: filters 24..1024, dense 256/128/64 (slow)")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    random.seed(a.seed)
    torch.set_num_threads(2)

    runs = read_runs(a.tracks)
    w, keys = cut_windows(runs, a.stride)
    if len(w) < 10:
        raise SystemExit("%s: only %d windows of %d frames; more tracks needed" % (a.tracks, len(w), BETA))
    # Validation: whole tracks, about 20 % of the windows.
    tracks = sorted(set(keys))
    random.shuffle(tracks)
    val_tracks = set(tracks[: max(1, len(tracks) // 5)])
    is_val = torch.tensor([k in val_tracks for k in keys])
    past, future = w[:, :ALPHA], w[:, ALPHA:]
    last = past[:, -1:, :]
    train_past = past[~is_val] - last[~is_val]
    train_future = future[~is_val] - last[~is_val]
    in_mean, in_std = train_past.mean(dim=(0, 1)), train_past.std(dim=(0, 1)).clamp(min=1e-6)
    out_mean, out_std = train_future.mean(dim=(0, 1)), train_future.std(dim=(0, 1)).clamp(min=1e-6)

    def inputs(p):  # [n][ALPHA][2] px -> [n][2][ALPHA] normalised
        return ((p - p[:, -1:, :] - in_mean) / in_std).transpose(1, 2).float()

    def targets(p, f):  # -> [n][2 * H] normalised, (x0, y0, x1, y1, ...)
        return ((f - p[:, -1:, :] - out_mean) / out_std).reshape(len(p), -1).float()

    filters, dense = ([24, 32, 64, 128, 256, 512, 1024], [256, 128, 64]) if a.paper else ([24, 32, 64, 64], [64])
    net = PaperNet(filters, dense, BETA - ALPHA)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    xt, yt = inputs(past[~is_val]), targets(past[~is_val], future[~is_val])
    xv, yv = inputs(past[is_val]), targets(past[is_val], future[is_val])
    for epoch in range(a.epochs):
        perm = torch.randperm(len(xt))
        for i in range(0, len(xt), 32):
            idx = perm[i:i + 32]
            opt.zero_grad()
            loss = torch.nn.functional.mse_loss(net(xt[idx]), yt[idx])
            loss.backward()
            opt.step()
        with torch.no_grad():
            pred = net(xv).double().reshape(len(xv), -1, 2) * out_std + out_mean
            truth = yv.double().reshape(len(yv), -1, 2) * out_std + out_mean
            ade = (pred - truth).norm(dim=2).mean().item()
        print("epoch %d: validation ADE %.2f px on %d windows (%d training)" % (epoch + 1, ade, len(xv), len(xt)))

    meta = {"trajcast.alpha": ALPHA, "trajcast.beta": BETA, "trajcast.strategy": "joint",
            "trajcast.input_features": "x,y", "trajcast.relative_to_last": True,
            "trajcast.input_mean": in_mean.tolist(), "trajcast.input_std": in_std.tolist(),
            "trajcast.output_mean": out_mean.tolist(), "trajcast.output_std": out_std.tolist(),
            "trajcast.residual_base": "none",
            "trajcast.provenance.method": "pytorch_paper_cnn",
            "trajcast.provenance.training_data_sha256": hashlib.sha256(open(a.tracks, "rb").read()).hexdigest(),
            "trajcast.provenance.settings_json": json.dumps({"epochs": a.epochs, "stride": a.stride, "filters": filters,
                                                             "dense": dense, "torch": torch.__version__}),
            "trajcast.provenance.metrics": {"val_ade": ade}}
    f = io.BytesIO()
    net.eval()
    torch.onnx.export(net, torch.zeros(1, 2, ALPHA), f, opset_version=a.opset, input_names=["input"],
                      output_names=["forecast"], dynamic_axes={"input": {0: "batch"}, "forecast": {0: "batch"}})
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "model.onnx")
    with open(path + ".tmp", "wb") as out:
        out.write(f.getvalue() + metadata_props(meta))
    os.replace(path + ".tmp", path)
    print("wrote %s (opset %d, %d windows of %s)" % (path, a.opset, len(w), a.tracks))


if __name__ == "__main__":
    main()
