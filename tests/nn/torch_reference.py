#!/usr/bin/python3
"""PyTorch reference for tests/nn/cnn_torch_test.cc.

Usage: torch_reference.py ROOT. Every subdirectory of ROOT is one case written by the test:
  config.txt   lines "key v1 v2 ...": filters, kernel, dense, input_steps, output_steps,
               activation (linear|relu), batch, adam_steps, lr, beta1, beta2, eps, and
               optionally input_channels (2 = x, y, the default; 4 = x, y, w, h),
               pool (max, the default, or flatten: [batch][time][channel] reshaped to
               [batch][time*channel]; filters may then be empty), and
               loss (mse, the default, or "ade SX SY EPS": the mean over batch and steps of
               sqrt(SX^2 ex^2 + SY^2 ey^2 + EPS))
  params.bin   float32, all tensors in trajcast order and layout (conv [out][kernel][in])
  inputs.bin   float32 [batch][input_steps*input_channels];  targets.bin float32 [batch][output_steps*2]
Writes, in float64 computed from those float32 values:
  forward.bin  [batch][output_steps*2]; loss.txt; grads.bin (trajcast order and layout);
  params_after.bin after adam_steps torch.optim.Adam steps on the same batch.
Exit code 3 when torch cannot be imported (the test skips).
"""
import os
import sys
import warnings

# torch warns that padding='same' with an even kernel copies the input; that is expected here.
warnings.filterwarnings("ignore", message="Using padding='same' with even kernel")

try:
    import numpy as np
    import torch
except ImportError as e:  # pragma: no cover
    print(f"torch not importable: {e}")
    sys.exit(3)


def read_config(path):
    cfg = {}
    with open(path) as f:
        for line in f:
            parts = line.split()
            if parts:
                cfg[parts[0]] = parts[1:]
    return cfg


class Net(torch.nn.Module):
    def __init__(self, filters, kernel, dense, input_steps, output_steps, relu, input_channels=2,
                 flatten=False):
        super().__init__()
        self.input_steps = input_steps
        self.input_channels = input_channels
        self.relu = relu
        self.flatten = flatten
        convs, c = [], input_channels
        for f in filters:
            convs.append(torch.nn.Conv1d(c, f, kernel, padding="same"))
            c = f
        self.convs = torch.nn.ModuleList(convs)
        if flatten:
            c *= input_steps
        layers = []
        for d in dense:
            layers.append(torch.nn.Linear(c, d))
            c = d
        self.dense = torch.nn.ModuleList(layers)
        self.head = torch.nn.Linear(c, 2 * output_steps)

    def forward(self, x):
        h = x.view(x.shape[0], self.input_steps, self.input_channels).transpose(1, 2)  # [batch][channel][time]
        for conv in self.convs:
            h = conv(h)
            if self.relu:
                h = torch.relu(h)
        if self.flatten:  # [batch][channel][time] -> [batch][time][channel] -> [batch][time*channel]
            h = h.transpose(1, 2).reshape(h.shape[0], -1)
        else:
            h = h.max(dim=2).values  # global max pool over time
        for layer in self.dense:
            h = layer(h)
            if self.relu:
                h = torch.relu(h)
        return self.head(h)

    def tensors(self):
        """(parameter, is_conv_weight) in trajcast order."""
        out = []
        for conv in self.convs:
            out += [(conv.weight, True), (conv.bias, False)]
        for layer in list(self.dense) + [self.head]:
            out += [(layer.weight, False), (layer.bias, False)]
        return out


def to_torch_layout(flat, param, is_conv):
    if is_conv:  # trajcast [out][k][in] -> torch [out][in][k]
        o, i, k = param.shape
        return flat.reshape(o, k, i).transpose(0, 2, 1)
    return flat.reshape(param.shape)


def to_trajcast_layout(t, is_conv):
    a = t.detach().numpy()
    if is_conv:
        a = a.transpose(0, 2, 1)
    return a.reshape(-1)


def make_loss(cfg):
    spec = cfg.get("loss", ["mse"])
    if spec[0] == "mse":
        return torch.nn.functional.mse_loss  # mean over batch, steps and coordinates
    assert spec[0] == "ade", spec
    sx, sy, eps = (float(v) for v in spec[1:4])

    def ade(out, y):
        e = (out - y).view(out.shape[0], -1, 2)  # [batch][step][x, y]
        return torch.sqrt(sx * sx * e[..., 0] ** 2 + sy * sy * e[..., 1] ** 2 + eps).mean()
    return ade


def run_case(d):
    cfg = read_config(os.path.join(d, "config.txt"))
    ints = lambda k: [int(v) for v in cfg.get(k, [])]
    net = Net(ints("filters"), ints("kernel")[0], ints("dense"), ints("input_steps")[0],
              ints("output_steps")[0], cfg["activation"][0] == "relu",
              ints("input_channels")[0] if "input_channels" in cfg else 2,
              cfg.get("pool", ["max"])[0] == "flatten").double()
    loss_fn = make_loss(cfg)
    batch = ints("batch")[0]
    flat = np.fromfile(os.path.join(d, "params.bin"), dtype=np.float32).astype(np.float64)
    offset = 0
    with torch.no_grad():
        for p, is_conv in net.tensors():
            n = p.numel()
            p.copy_(torch.from_numpy(to_torch_layout(flat[offset:offset + n], p, is_conv).copy()))
            offset += n
    assert offset == flat.size, f"{d}: {flat.size} floats for {offset} parameters"
    x = torch.from_numpy(np.fromfile(os.path.join(d, "inputs.bin"), dtype=np.float32)
                         .astype(np.float64).reshape(batch, -1))
    y = torch.from_numpy(np.fromfile(os.path.join(d, "targets.bin"), dtype=np.float32)
                         .astype(np.float64).reshape(batch, -1))

    out = net(x)
    loss = loss_fn(out, y)
    net.zero_grad()
    loss.backward()
    out.detach().numpy().astype(np.float64).tofile(os.path.join(d, "forward.bin"))
    with open(os.path.join(d, "loss.txt"), "w") as f:
        f.write(repr(loss.item()) + "\n")
    np.concatenate([to_trajcast_layout(p.grad, c) for p, c in net.tensors()]).tofile(
        os.path.join(d, "grads.bin"))

    steps = ints("adam_steps")[0]
    fl = lambda k: float(cfg[k][0])
    opt = torch.optim.Adam(net.parameters(), lr=fl("lr"), betas=(fl("beta1"), fl("beta2")),
                           eps=fl("eps"))
    for _ in range(steps):
        opt.zero_grad()
        loss_fn(net(x), y).backward()
        opt.step()
    np.concatenate([to_trajcast_layout(p, c) for p, c in net.tensors()]).tofile(
        os.path.join(d, "params_after.bin"))


def main():
    root = sys.argv[1]
    torch.set_num_threads(1)
    for name in sorted(os.listdir(root)):
        d = os.path.join(root, name)
        if os.path.isdir(d):
            run_case(d)
    print(f"torch {torch.__version__}: wrote references in {root}")


if __name__ == "__main__":
    main()
