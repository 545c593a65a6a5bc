#!/usr/bin/python3
"""PyTorch peer of bench/train/train_bench.cc: the same paper CNN, the same training step.

Conv1d(padding='same') x7 (24..1024 filters, kernel 3, linear) -> max over time -> Linear
256/128/64 -> Linear head 50; MSE; torch.optim.Adam(lr=1e-4). One step = zero_grad, forward,
loss, backward, Adam step, as a training loop does. Prints one line per batch size and backend:
  batch <B> backend <mkldnn|native> steps <n> seconds <s> windows_per_s <w>
With --serve it instead reads commands "measure <B> <backend> <seconds>" from stdin, one per line,
and answers each with that line, so a driver can interleave its own runs with torch's ("quit" ends).
Exit code 3 when torch cannot be imported.
"""
import argparse
import sys
import time

try:
    import torch
except ImportError as e:
    print(f"torch not importable: {e}")
    sys.exit(3)


class PaperCnn(torch.nn.Module):
    def __init__(self, filters, kernel, dense, input_steps, output_steps):
        super().__init__()
        self.input_steps = input_steps
        layers, c = [], 2
        for f in filters:
            layers.append(torch.nn.Conv1d(c, f, kernel, padding="same"))
            c = f
        self.convs = torch.nn.Sequential(*layers)
        hidden = []
        for d in dense:
            hidden.append(torch.nn.Linear(c, d))
            c = d
        hidden.append(torch.nn.Linear(c, 2 * output_steps))
        self.dense = torch.nn.Sequential(*hidden)

    def forward(self, x):
        h = self.convs(x.view(x.shape[0], self.input_steps, 2).transpose(1, 2))
        return self.dense(h.amax(dim=2))


def measure(batch, seconds, min_steps, pool):
    torch.manual_seed(1)
    net = PaperCnn([24, 32, 64, 128, 256, 512, 1024], 3, [256, 128, 64], 25, 25)
    opt = torch.optim.Adam(net.parameters(), lr=1e-4)
    xs = [torch.randn(batch, 50) for _ in range(pool)]
    ys = [torch.randn(batch, 50) for _ in range(pool)]

    def step(i):
        opt.zero_grad(set_to_none=True)
        loss = torch.nn.functional.mse_loss(net(xs[i % pool]), ys[i % pool])
        loss.backward()
        opt.step()

    for i in range(3):
        step(i)
    n, start = 0, time.perf_counter()
    while True:
        step(n)
        n += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds and n >= min_steps:
            return n, elapsed


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--batches", default="3,32")
    p.add_argument("--threads", type=int, required=True)
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--min-steps", type=int, default=10)
    p.add_argument("--pool", type=int, default=16)
    p.add_argument("--backends", default="mkldnn,native",
                   help="mkldnn: torch's default CPU path (oneDNN convolutions); native: "
                        "torch.backends.mkldnn disabled (im2col + BLAS)")
    p.add_argument("--serve", action="store_true")
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    print(f"torch {torch.__version__} threads {torch.get_num_threads()} "
          f"mkldnn_available {int(torch.backends.mkldnn.is_available())}", flush=True)

    def run(b, backend, seconds):
        torch.backends.mkldnn.enabled = backend == "mkldnn"
        n, el = measure(b, seconds, a.min_steps, a.pool)
        print(f"batch {b} backend {backend} steps {n} seconds {el:.3f} "
              f"windows_per_s {n * b / el:.2f}", flush=True)

    if a.serve:
        for line in sys.stdin:
            words = line.split()
            if not words or words[0] == "quit":
                break
            if words[0] != "measure" or len(words) != 4:
                print(f"error: bad command {line.strip()!r}", flush=True)
                continue
            run(int(words[1]), words[2], float(words[3]))
        return
    for b in [int(s) for s in a.batches.split(",")]:
        for backend in a.backends.split(","):
            run(b, backend, a.seconds)


if __name__ == "__main__":
    main()
