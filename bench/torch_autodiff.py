#!/usr/bin/python3
"""PyTorch CPU reference for bench/bench_autodiff.cpp (Debian python3-torch); same workloads.
Prints one line per measurement: name threads value unit."""
import time
import torch

def timeit(fn, min_time=2.0):
    fn()  # warm-up
    n, t0 = 0, time.perf_counter()
    while True:
        fn(); n += 1
        dt = time.perf_counter() - t0
        if dt >= min_time:
            return dt / n

CHAIN = 1000
for threads in (1, 2):
    torch.set_num_threads(threads)
    x = torch.rand(4, 4, requires_grad=True)

    def fwd():
        y = x
        for _ in range(CHAIN):
            y = y + x
        return y

    def fwd_bwd():
        y = fwd()
        y.sum().backward()
        x.grad = None

    print(f"tape_overhead_forward {threads} {timeit(fwd) / CHAIN * 1e9:.1f} ns/op", flush=True)
    print(f"tape_overhead_backward {threads} {timeit(fwd_bwd) / CHAIN * 1e9:.1f} ns/op", flush=True)

    g = torch.Generator().manual_seed(2)
    xb = torch.rand(4096, 256, generator=g) * 2 - 1
    target = torch.rand(4096, 256, generator=g) * 2 - 1
    params = []
    for _ in range(3):
        params.append(((torch.rand(256, 256, generator=g) * 2 - 1) / 16).requires_grad_())
        params.append(torch.zeros(1, 256, requires_grad=True))

    def step():
        h = xb
        for l in range(3):
            h = h @ params[2 * l] + params[2 * l + 1]
            if l < 2:
                h = torch.relu(h)
        loss = ((h - target) ** 2).mean()
        for p in params:
            p.grad = None
        loss.backward()
        with torch.no_grad():
            for p in params:
                p -= 0.01 * p.grad

    print(f"mlp_step {threads} {timeit(step) * 1e3:.2f} ms/step", flush=True)

    a = torch.rand(1024, 1024); b = torch.rand(1024, 1024)
    t = timeit(lambda: a @ b)
    print(f"matmul_1024 {threads} {2 * 1024 ** 3 / t / 1e9:.1f} GFLOP/s", flush=True)
