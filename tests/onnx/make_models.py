#!/usr/bin/python3
"""Writes the ONNX test models of tests/onnx once (a CTest fixture): the Target matrix of issue 23
(PyTorch's torch.onnx.export at opsets 11, 13, 14, 17 x linear / ReLU x max pool / flatten x
kernel 3 / 5 x joint / independent x 2 / 4 input channels), each with windows and PyTorch's own
float64 forecasts for them, and the bad inputs the importer must refuse.

Usage: make_models.py OUT_DIR   (writes OUT_DIR/matrix.tsv, OUT_DIR/<name>.onnx, <name>.json,
OUT_DIR/bad/<case>.onnx and OUT_DIR/bad.tsv: case, file, meta or -, words the error must hold)
"""
import copy
import io
import json
import os
import sys

try:
    import numpy as np
    import torch
    import torch.nn.functional as F
    import onnx
    import onnx.checker
    import onnx.helper as oh
except ImportError as e:  # the tests then report skipped, naming what is missing
    if __name__ == "__main__":
        os.makedirs(sys.argv[1], exist_ok=True)
        with open(os.path.join(sys.argv[1], "SKIPPED"), "w") as f:
            f.write(("onnx" if "onnx" in str(e) else "torch") + "\t" + str(e) + "\n")
        sys.exit(0)
    raise

ALPHA, BETA = 25, 50
H = BETA - ALPHA
OPSETS = (11, 13, 14, 17)


class Net(torch.nn.Module):
    """The paper's network, small: conv filters, a pool over time or a flatten, one hidden dense,
    the head of 2 * steps. `form` picks how PyTorch writes the pool / flatten / dense ops, so the
    matrix covers MaxPool, ReduceMax, Flatten, a constant Reshape, Gemm and MatMul + Add."""

    def __init__(self, channels, kernel, relu, pool, steps, form):
        super().__init__()
        self.relu, self.pool, self.form = relu, pool, form
        self.convs = torch.nn.ModuleList(
            [torch.nn.Conv1d(channels, 16, kernel, padding=(kernel - 1) // 2),
             torch.nn.Conv1d(16, 16, kernel, padding=(kernel - 1) // 2)])
        width = 16 if pool == "max" else 16 * ALPHA
        self.hidden = torch.nn.Linear(width, 32)
        self.head = torch.nn.Linear(32, 2 * steps)

    def forward(self, x):
        for c in self.convs:
            x = c(x)
            x = torch.relu(x) if self.relu else x
        if self.pool == "max":
            x = F.max_pool1d(x, ALPHA).flatten(1) if self.form == 0 else x.amax(dim=2)
        else:
            x = torch.nn.Flatten()(x) if self.form == 0 else x.reshape(-1, 16 * ALPHA)
        if self.form == 0:
            x = self.hidden(x)
        else:  # MatMul + Add
            x = torch.matmul(x, self.hidden.weight.t()) + self.hidden.bias
        x = torch.relu(x) if self.relu else x
        return self.head(x)


class Independent(torch.nn.Module):
    """Five networks, each predicting its block of 5 horizon steps from the same input."""

    def __init__(self, **kw):
        super().__init__()
        self.nets = torch.nn.ModuleList([Net(steps=5, **kw) for _ in range(5)])

    def forward(self, x):
        return tuple(n(x) for n in self.nets)


def metadata(strategy, channels, residual):
    m = {"trajcast.alpha": ALPHA, "trajcast.beta": BETA, "trajcast.strategy": strategy,
         "trajcast.input_features": "x,y,w,h" if channels == 4 else "x,y",
         "trajcast.relative_to_last": True,
         "trajcast.input_mean": [0.5, -0.2] + ([110.0, 75.0] if channels == 4 else []),
         "trajcast.input_std": [20.0, 6.0] + ([45.0, 30.0] if channels == 4 else []),
         "trajcast.output_mean": [3.0, 0.5], "trajcast.output_std": [30.0, 8.0],
         "trajcast.residual_base": "constant_velocity" if residual else "none"}
    if residual:
        m["trajcast.velocity_span"] = 4
    return m


def windows(count, channels, seed):
    """Random walks in pixels, rounded to float32 (what the runtime is fed): [count][ALPHA][C]."""
    rng = np.random.default_rng(seed)
    out = np.zeros((count, ALPHA, channels))
    for r in range(count):
        x, y = 150 + 950 * rng.random(), 140 + 120 * rng.random()
        vx, vy = 16 * rng.random() - 8, 4 * rng.random() - 2
        bw = 40 + 160 * rng.random()
        bh = bw * (0.6 + 0.3 * rng.random())
        for t in range(ALPHA):
            out[r, t, :2] = x, y
            if channels == 4:
                out[r, t, 2:] = bw, bh
            vx += 0.6 * (rng.random() - 0.5)
            vy += 0.3 * (rng.random() - 0.5)
            x, y = x + vx, y + vy
            bw *= 1 + 0.01 * (rng.random() - 0.3)
            bh *= 1 + 0.01 * (rng.random() - 0.3)
    return out.astype(np.float32).astype(np.float64)


def forecasts(model, meta, px):
    """PyTorch's float64 forward, with the schema's normalisation around it: [count][2 * H] px."""
    c = px.shape[2]
    mean, std = np.array(meta["trajcast.input_mean"]), np.array(meta["trajcast.input_std"])
    last = px[:, -1, :2]
    ref = np.concatenate([last, np.zeros((px.shape[0], c - 2))], axis=1)
    x = (px - ref[:, None, :] - mean) / std
    net = copy.deepcopy(model).double().eval()
    with torch.no_grad():
        outs = net(torch.from_numpy(x.transpose(0, 2, 1).copy()))
    outs = outs if isinstance(outs, tuple) else (outs,)
    out = np.concatenate([o.numpy() for o in outs], axis=1).reshape(px.shape[0], H, 2)
    out = out * np.array(meta["trajcast.output_std"]) + np.array(meta["trajcast.output_mean"])
    if meta["trajcast.residual_base"] == "constant_velocity":
        span = meta["trajcast.velocity_span"]
        v = (last - px[:, -1 - span, :2]) / span
        base = last[:, None, :] + np.arange(1, H + 1)[None, :, None] * v[:, None, :]
    else:
        base = last[:, None, :]
    return (out + base).reshape(px.shape[0], 2 * H)


def export(model, channels, opset, meta, path, dynamic=True, dtype=torch.float32, dummy=None):
    f = io.BytesIO()
    n_out = len(model.nets) if isinstance(model, Independent) else 1
    names = ["forecast"] if n_out == 1 else ["forecast_%d" % j for j in range(n_out)]
    axes = {n: {0: "batch"} for n in ["input"] + names} if dynamic else None
    torch.onnx.export(model.to(dtype), torch.zeros(*(dummy or (1, channels, ALPHA)), dtype=dtype), f, opset_version=opset,
                      input_names=["input"], output_names=names, dynamic_axes=axes)
    m = onnx.load_from_string(f.getvalue())
    for k, v in (meta or {}).items():
        m.metadata_props.add(key=k, value=v if isinstance(v, str) else json.dumps(v))
    onnx.checker.check_model(m)
    onnx.save(m, path)
    return m


def write_matrix(out):
    rows = []
    seed = 0
    for opset in OPSETS:
        for act in ("linear", "relu"):
            for pool in ("max", "flatten"):
                for kernel in (3, 5):
                    for strategy in ("joint", "independent"):
                        for channels in (2, 4):
                            seed += 1
                            torch.manual_seed(seed)
                            kw = dict(channels=channels, kernel=kernel, relu=act == "relu", pool=pool,
                                      form=seed % 2)
                            model = Net(steps=H, **kw) if strategy == "joint" else Independent(**kw)
                            meta = metadata(strategy, channels, residual=seed % 3 == 0)
                            name = "o%d_%s_%s_k%d_%s_c%d" % (opset, act, pool, kernel, strategy, channels)
                            export(model, channels, opset, meta, os.path.join(out, name + ".onnx"))
                            px = windows(8, channels, seed)
                            with open(os.path.join(out, name + ".json"), "w") as f:
                                json.dump({"count": 8, "alpha": ALPHA, "channels": channels,
                                           "px": px.reshape(-1).tolist(),
                                           "expected": forecasts(model, meta, px).reshape(-1).tolist()}, f)
                            rows.append(name)
    # One file without metadata_props, its keys in a JSON file for --meta.
    m = onnx.load(os.path.join(out, "o14_relu_max_k3_independent_c4.onnx"))
    keys = {p.key: json.loads(p.value) if p.value[:1] in "[{0123456789-" or p.value in ("true", "false") else p.value
            for p in m.metadata_props}
    del m.metadata_props[:]
    onnx.save(m, os.path.join(out, "nometa.onnx"))
    with open(os.path.join(out, "nometa.json"), "w") as f:
        json.dump(keys, f)
    with open(os.path.join(out, "matrix.tsv"), "w") as f:
        f.write("\n".join(rows) + "\n")


class Custom(torch.nn.Module):
    def __init__(self, body):
        super().__init__()
        self.body = body

    def forward(self, x):
        return self.body(x)


def write_bad(out):
    bad = os.path.join(out, "bad")
    os.makedirs(bad, exist_ok=True)
    meta = metadata("joint", 2, False)
    cases = []

    def case(name, words, meta_file="-"):
        cases.append("\t".join([name, name + ".onnx", meta_file, words]))

    def save(name, model, words, **kw):
        export(model, kw.pop("channels", 2), kw.pop("opset", 13), kw.pop("meta", meta), os.path.join(bad, name + ".onnx"), **kw)
        case(name, words)

    torch.manual_seed(7)
    good = Net(channels=2, kernel=3, relu=False, pool="max", steps=H, form=0)
    save("unsupported_op", Custom(torch.nn.Sequential(good.convs[0], torch.nn.Tanh(), good.convs[1],
                                                      torch.nn.AdaptiveMaxPool1d(1), torch.nn.Flatten(),
                                                      torch.nn.Linear(16, 2 * H))),
         "Tanh|opset 13|operator not supported")
    # A 2-D convolution: PyTorch's Conv2d (its input is rank 4), and a 2-D kernel on a rank-3 input
    # (onnx.helper: the Conv node itself is refused).
    save("conv2d_input", Custom(torch.nn.Sequential(torch.nn.Conv2d(2, 4, (1, 3), padding=(0, 1)), torch.nn.Flatten(),
                                                    torch.nn.Linear(4 * ALPHA, 2 * H))),
         "rank 4", dummy=(1, 2, 1, ALPHA))
    w = oh.make_tensor("w", onnx.TensorProto.FLOAT, [4, 2, 1, 3], [0.1] * 24)
    g = oh.make_graph([oh.make_node("Conv", ["input", "w"], ["c"], kernel_shape=[1, 3], pads=[0, 1, 0, 1]),
                       oh.make_node("GlobalMaxPool", ["c"], ["p"]), oh.make_node("Flatten", ["p"], ["forecast"])],
                      "conv2d", [oh.make_tensor_value_info("input", onnx.TensorProto.FLOAT, ["batch", 2, ALPHA])],
                      [oh.make_tensor_value_info("forecast", onnx.TensorProto.FLOAT, ["batch", 4])], [w])
    m = oh.make_model(g, opset_imports=[oh.make_opsetid("", 13)])
    for k, v in meta.items():
        m.metadata_props.add(key=k, value=v if isinstance(v, str) else json.dumps(v))
    onnx.save(m, os.path.join(bad, "conv2d.onnx"))
    case("conv2d", "(Conv, opset 13)|2-D convolution")
    save("dilation", Custom(torch.nn.Sequential(torch.nn.Conv1d(2, 8, 3, padding=2, dilation=2),
                                                torch.nn.AdaptiveMaxPool1d(1), torch.nn.Flatten(), torch.nn.Linear(8, 2 * H))),
         "dilation 2")
    save("groups", Custom(torch.nn.Sequential(torch.nn.Conv1d(2, 8, 3, padding=1, groups=2),
                                              torch.nn.AdaptiveMaxPool1d(1), torch.nn.Flatten(), torch.nn.Linear(8, 2 * H))),
         "group 2")
    class ViewNet(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.c, self.fc = torch.nn.Conv1d(2, 8, 3, padding=1), torch.nn.Linear(8 * ALPHA, 2 * H)

        def forward(self, x):
            y = self.c(x)
            return self.fc(y.view(y.size(0), -1))
    save("dynamic_reshape", ViewNet(), "computed at run time")
    save("wrong_dtype", copy.deepcopy(good), "element type DOUBLE", dtype=torch.float64)
    mlp = torch.nn.Linear(2 * ALPHA, 2 * H)
    f = io.BytesIO()
    torch.onnx.export(mlp, torch.zeros(1, 2 * ALPHA), f, opset_version=13, input_names=["input"])
    m = onnx.load_from_string(f.getvalue())
    for k, v in meta.items():
        m.metadata_props.add(key=k, value=v if isinstance(v, str) else json.dumps(v))
    onnx.save(m, os.path.join(bad, "wrong_rank.onnx"))
    case("wrong_rank", "rank 2")
    # The time axis dynamic, and the metadata's alpha (20) disagreeing with the flatten's width.
    flat = Net(channels=2, kernel=3, relu=False, pool="flatten", steps=H, form=0)
    f = io.BytesIO()
    torch.onnx.export(flat, torch.zeros(1, 2, ALPHA), f, opset_version=13, input_names=["input"],
                      dynamic_axes={"input": {0: "batch", 2: "time"}})
    m = onnx.load_from_string(f.getvalue())
    for k, v in dict(meta, **{"trajcast.alpha": 20, "trajcast.beta": 45}).items():
        m.metadata_props.add(key=k, value=v if isinstance(v, str) else json.dumps(v))
    onnx.save(m, os.path.join(bad, "dynamic_time.onnx"))
    case("dynamic_time", "takes 400 features, its input has 320|'time') is dynamic, taken as trajcast.alpha = 20")
    save("opset_9", copy.deepcopy(good), "opset 9", opset=9)
    # External data: every tensor in a file beside the model.
    m = onnx.load(os.path.join(out, "o13_linear_max_k3_joint_c2.onnx"))
    onnx.save(m, os.path.join(bad, "external_data.onnx"), save_as_external_data=True, all_tensors_to_one_file=True,
              location="external_data.bin", size_threshold=0)
    case("external_data", "external data file 'external_data.bin'")
    # A local function, as a PyTorch 2 dynamo export writes them (built with onnx.helper: torch 1.13 cannot).
    fn = oh.make_function("pkg.torch", "Block", ["x"], ["y"], [oh.make_node("Relu", ["x"], ["y"])],
                          [oh.make_opsetid("", 17)])
    g = oh.make_graph([oh.make_node("Block", ["input"], ["forecast"], domain="pkg.torch")], "dynamo",
                      [oh.make_tensor_value_info("input", onnx.TensorProto.FLOAT, ["batch", 2, ALPHA])],
                      [oh.make_tensor_value_info("forecast", onnx.TensorProto.FLOAT, ["batch", 2 * H])])
    m = oh.make_model(g, opset_imports=[oh.make_opsetid("", 18), oh.make_opsetid("pkg.torch", 1)], functions=[fn])
    onnx.save(m, os.path.join(bad, "dynamo_functions.onnx"))
    case("dynamo_functions", "local function|dynamo=False")
    good_bytes = open(os.path.join(out, "o13_linear_max_k3_joint_c2.onnx"), "rb").read()
    open(os.path.join(bad, "truncated.onnx"), "wb").write(good_bytes[: len(good_bytes) // 2])
    case("truncated", "not an ONNX model")
    open(os.path.join(bad, "not_onnx.onnx"), "w").write("track_id,frame,cx,cy\n1,0,10,20\n")
    case("not_onnx", "not an ONNX model")
    # Metadata: a key missing, and a key contradicted by --meta.
    save("missing_key", copy.deepcopy(good), "'trajcast.output_std'|missing",
         meta={k: v for k, v in meta.items() if k != "trajcast.output_std"})
    with open(os.path.join(bad, "contradiction.json"), "w") as f:
        json.dump({"trajcast.alpha": 20}, f)
    export(copy.deepcopy(good), 2, 13, meta, os.path.join(bad, "contradiction.onnx"))
    case("contradiction", "'trajcast.alpha'|contradictory", "contradiction.json")
    save("channels_mismatch", copy.deepcopy(good), "'trajcast.input_features'|dimension 1",
         meta=dict(meta, **{"trajcast.input_features": "x,y,w,h", "trajcast.input_mean": [0, 0, 0, 0],
                            "trajcast.input_std": [1, 1, 1, 1]}))
    with open(os.path.join(out, "bad.tsv"), "w") as f:
        f.write("\n".join(cases) + "\n")


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    if os.path.exists(os.path.join(out, "SKIPPED")):
        os.remove(os.path.join(out, "SKIPPED"))
    torch.set_num_threads(1)
    write_matrix(out)
    write_bad(out)


if __name__ == "__main__":
    main()
