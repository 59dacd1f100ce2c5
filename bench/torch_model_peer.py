#!/usr/bin/python3
"""PyTorch peer of the pelvimesh network (nn/, nn/README.md) for bench/run_train_step.sh.

The same layers, widths and parameter names as nn::Model (nn::ModelConfig{}):
  EdgeConv  h = act([x_i, x_j - x_i] W + b), max over neighbours j, LayerNorm; run as
            a_i + max_j c_j with [a, c] = x [W_a - W_b, W_b] (+ b on a), the identity of nn/README.md
            (leaky ReLU 0.2 is nondecreasing, so it commutes with the max)
  keys      point features max-pooled over the occupied cells of the 8^3 grid, + the cell centre
  attention 2 heads, template features as queries, each template attends to its own cloud;
            residual + LayerNorm
  GeoConv   y = sum_{j in N(i) and i} w_ij x_j W + b, single RBF gate, sigma = mean edge length,
            the sparse sum on the narrower side; icosphere U-Net 4/3/2 with mean pool / unpool
  head      EdgeConv to 3 channels, no activation, no norm
The inputs, the graphs, the template hierarchy and the initial weights come from the file that
`bench_train_step export FILE` writes, so both engines run the same step on the same numbers.

  torch_model_peer.py check FILE     parity: sample 0's output, the first step's loss and every
                                     parameter's gradient against the engine's (asserts)
  torch_model_peer.py time FILE [--threads N] [--steps S] [--warmup W] [--batching batched|per-sample]
                                     times S training steps (forward + loss + backward + Adam,
                                     batch 8); prints one key=value line like bench_train_step

Implementation choices (the fastest found for PyTorch 1.13 CPU, measured in this script's
development): neighbour max by index_select + view + max(dim) (mesh graphs padded to the
largest degree with a repeated neighbour, which leaves the max unchanged); GeoConv, pooling and
unpooling as constant sparse CSR matrices with their transposes kept for the backward (a small
autograd.Function; torch.sparse.mm re-transposes in every backward); the cell max by
segment_reduce over the points sorted by cell (3x faster than scatter_reduce "amax"). `batched` runs the 8 samples as one forward (block-diagonal graphs, keys padded and
masked); `per-sample` runs 8 forwards of one sample and accumulates the gradients.
"""
import argparse
import math
import resource
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

SLOPE = 0.2
LN_EPS = 1e-5


def peak_rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def read_arrays(path):
    dtypes = {"f4": np.float32, "f8": np.float64, "i4": np.int32}
    out = {}
    with open(path, "rb") as f:
        if f.readline().decode().strip() != "pelvimesh-bench-arrays/1":
            sys.exit(f"{path}: not a pelvimesh-bench-arrays/1 file")
        while True:
            line = f.readline().decode().strip()
            if line == "end":
                return out
            if not line:
                sys.exit(f"{path}: truncated")
            name, dtype, rows, cols = line.split()
            rows, cols = int(rows), int(cols)
            dt = np.dtype(dtypes[dtype]).newbyteorder("<")
            data = np.frombuffer(f.read(rows * cols * dt.itemsize), dtype=dt).reshape(rows, cols)
            out[name] = data


# --- structure (off the graph, prepared once like the engine's TemplateStructure) -----------

def lists(a, name):
    off, idx = a[name + ".offset"].ravel(), a[name + ".index"].ravel()
    return [idx[off[i]:off[i + 1]].tolist() for i in range(len(off) - 1)]


def padded(neighbours):
    """N x D long tensor of each node's neighbours, padded by repeating the first one."""
    D = max(len(n) for n in neighbours)
    return torch.tensor([n + [n[0]] * (D - len(n)) for n in neighbours], dtype=torch.long)


class SparseOperator:
    """A constant sparse matrix S and its transpose, both CSR: S @ x with dx = S^T dy. (torch.sparse.mm
    transposes S again in every backward, which costs several times the product itself.)"""

    def __init__(self, rows, cols, n_rows, n_cols, values):
        coo = torch.sparse_coo_tensor(torch.tensor([rows, cols], dtype=torch.long),
                                      torch.tensor(values, dtype=torch.float32), (n_rows, n_cols)).coalesce()
        self.S, self.ST = coo.to_sparse_csr(), coo.t().coalesce().to_sparse_csr()

    def __call__(self, x):
        return _SparseProduct.apply(x, self)


class _SparseProduct(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, op):
        ctx.op = op
        return op.S @ x

    @staticmethod
    def backward(ctx, g):
        return ctx.op.ST @ g, None


def block_diag_lists(neighbours, n, copies):
    return [[j + c * n for j in nb] for c in range(copies) for nb in neighbours]


class TemplateStructure:
    """Per-level mesh neighbours (EdgeConv), gated self-loop operators (GeoConv), pool/unpool, for B copies."""

    def __init__(self, a, sigma_factor, levels, copies):
        self.mesh, self.gate, self.pool, self.unpool, self.sizes = [], [], [], [], []
        for l in range(levels):
            V = a[f"template.{l}.V"]
            E = a[f"template.{l}.edges"]
            n = V.shape[0]
            nb = [[] for _ in range(n)]
            for u, v in E:
                nb[u].append(int(v)), nb[v].append(int(u))
            nb = [sorted(x) for x in nb]
            lengths = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
            sigma = sigma_factor[l] * lengths.mean()
            rows, cols, vals = [], [], []
            for c in range(copies):
                for i in range(n):
                    for j in sorted(nb[i] + [i]):
                        rows.append(i + c * n), cols.append(j + c * n)
                        vals.append(math.exp(-float(((V[i] - V[j]) ** 2).sum()) / (2 * sigma * sigma)))
            self.gate.append(SparseOperator(rows, cols, n * copies, n * copies, vals))
            self.mesh.append(padded(block_diag_lists(nb, n, copies)))
            self.sizes.append(n)
        for l in range(levels - 1):
            nf, nc = self.sizes[l], self.sizes[l + 1]
            for maps, n_out, n_in, store in ((lists(a, f"template.{l}.pool"), nc, nf, self.pool),
                                             (lists(a, f"template.{l}.unpool"), nf, nc, self.unpool)):
                rows, cols, vals = [], [], []
                for c in range(copies):
                    for i, src in enumerate(maps):
                        for j in src:
                            rows.append(i + c * n_out), cols.append(j + c * n_in), vals.append(1.0 / len(src))
                store.append(SparseOperator(rows, cols, n_out * copies, n_in * copies, vals))


class Batch:
    """The samples' inputs concatenated: point features, k-NN neighbours, cells, targets."""

    def __init__(self, a, samples, num_organs, template_V):
        feats, knn, cell, centres, targets, template_in, cell_counts = [], [], [], [], [], [], []
        offset, cell_offset = 0, 0
        V = torch.tensor(template_V, dtype=torch.float32)
        for s in samples:
            S = f"sample.{s}"
            P = a[S + ".points"]
            n = P.shape[0]
            organ = int(a[S + ".organ"][0, 0])
            onehot = np.zeros((n, num_organs))
            onehot[:, organ] = 1
            feats.append(np.hstack([P, a[S + ".normals"], onehot]))
            koff, ksrc = a[S + ".knn.offset"].ravel(), a[S + ".knn.source"].ravel()
            deg = np.diff(koff)
            assert (deg == deg[0]).all(), "k-NN graph of fixed degree expected"
            knn.append(ksrc.reshape(n, deg[0]) + offset)
            cop = a[S + ".cell_of_point"].ravel()
            cell.append(cop + cell_offset)
            centres.append(a[S + ".cell_centres"])
            cell_counts.append(a[S + ".cell_centres"].shape[0])
            targets.append(torch.tensor(a[S + ".target"]))
            t = torch.zeros(V.shape[0], 3 + num_organs)
            t[:, :3] = V
            t[:, 3 + organ] = 1
            template_in.append(t)
            offset += n
            cell_offset += cell_counts[-1]
        self.size = len(samples)
        self.point_in = torch.tensor(np.vstack(feats), dtype=torch.float32)
        self.knn = torch.tensor(np.vstack(knn), dtype=torch.long)
        self.cell_of_point = torch.tensor(np.concatenate(cell), dtype=torch.long)
        self.num_cells = cell_offset
        self.cell_centres = torch.tensor(np.vstack(centres), dtype=torch.float32)
        self.cell_counts = cell_counts
        self.template_in = torch.cat(template_in)
        self.target = torch.cat(targets)
        # Keys padded to the largest cell count of the batch: slot (s, m) <- cell index, mask.
        M = max(cell_counts)
        index = torch.zeros(self.size, M, dtype=torch.long)
        mask = torch.full((self.size, M), float("-inf"))
        start = 0
        for s, c in enumerate(cell_counts):
            index[s, :c] = torch.arange(start, start + c)
            mask[s, :c] = 0
            start += c
        self.key_index, self.key_mask = index, mask
        # Points grouped by cell (every cell is occupied) for the segment maximum.
        self.by_cell = torch.argsort(self.cell_of_point, stable=True)
        self.cell_sizes = torch.bincount(self.cell_of_point, minlength=self.num_cells)
        assert (self.cell_sizes > 0).all()


# --- the model --------------------------------------------------------------------------------

class Model(torch.nn.Module):
    def __init__(self, cfg):
        super().__init__()
        O, k, cells, Cp, Ct, heads, L = cfg["config"]
        W = cfg["unet_widths"]
        self.heads, self.Ct, self.L, self.W = heads, Ct, L, W
        self.shapes = {}  # name -> shape, in the engine's registration order

        def param(name, *shape):
            self.shapes[name] = shape
            self.register_parameter(name.replace(".", "_"), torch.nn.Parameter(torch.zeros(*shape)))

        def edge_conv(name, cin, cout, norm=True):
            param(name + ".weight", 2 * cin, cout)
            param(name + ".bias", 1, cout)
            if norm:
                param(name + ".norm.gain", 1, cout)
                param(name + ".norm.shift", 1, cout)

        def linear(name, cin, cout):
            param(name + ".weight", cin, cout)
            param(name + ".bias", 1, cout)

        edge_conv("point.ec1", 6 + O, Cp)
        edge_conv("point.ec2", Cp, Cp)
        edge_conv("template.ec", 3 + O, Ct)
        linear("attention.q", Ct, Ct)
        linear("attention.k", Cp + 3, Ct)
        linear("attention.v", Cp + 3, Ct)
        linear("attention.o", Ct, Ct)
        param("attention.norm.gain", 1, Ct)
        param("attention.norm.shift", 1, Ct)
        edge_conv("fuse.ec", Ct, W[0])
        for l in range(L):
            linear(f"unet.enc{l}", W[0] if l == 0 else W[l - 1], W[l])
            param(f"unet.enc{l}.norm.gain", 1, W[l])
            param(f"unet.enc{l}.norm.shift", 1, W[l])
        for l in range(L - 1):
            linear(f"unet.dec{l}", W[l + 1] + W[l], W[l])
            param(f"unet.dec{l}.norm.gain", 1, W[l])
            param(f"unet.dec{l}.norm.shift", 1, W[l])
        edge_conv("head", W[0], 3, norm=False)

    def p(self, name):
        return getattr(self, name.replace(".", "_"))

    def named(self):
        return [(n, self.p(n)) for n in self.shapes]

    def layer_norm(self, x, name):
        return F.layer_norm(x, (x.shape[1],), self.p(name + ".gain").view(-1), self.p(name + ".shift").view(-1), LN_EPS)

    def edge_conv(self, x, nbr, name, act=True, norm=True):
        w = self.p(name + ".weight")
        cin, cout = w.shape[0] // 2, w.shape[1]
        w_b = w[cin:]
        both = x @ torch.cat([w[:cin] - w_b, w_b], 1)
        a = both[:, :cout] + self.p(name + ".bias")
        c = both[:, cout:]
        y = a + c.index_select(0, nbr.reshape(-1)).view(nbr.shape[0], nbr.shape[1], cout).max(1).values
        if act:
            y = F.leaky_relu(y, SLOPE)
        return self.layer_norm(y, name + ".norm") if norm else y

    def linear(self, x, name):
        return torch.addmm(self.p(name + ".bias"), x, self.p(name + ".weight"))

    def geo_conv(self, x, gate, name):
        w = self.p(name + ".weight")
        if w.shape[1] < w.shape[0]:
            return gate(x @ w) + self.p(name + ".bias")
        return torch.addmm(self.p(name + ".bias"), gate(x), w)

    def attention(self, q, keys, batch):
        B, H, V = batch.size, self.heads, q.shape[0] // batch.size
        D = self.Ct // H
        Q = self.linear(q, "attention.q") * (1.0 / math.sqrt(D))
        K = self.linear(keys, "attention.k")
        Vv = self.linear(keys, "attention.v")
        Qh = Q.view(B, V, H, D).transpose(1, 2)                        # B x H x V x D
        if B == 1:
            Kh = K.view(1, -1, H, D).transpose(1, 2)                   # 1 x H x M x D
            Vh = Vv.view(1, -1, H, D).transpose(1, 2)
            scores = Qh @ Kh.transpose(2, 3)
        else:
            M = batch.key_index.shape[1]
            Kh = K[batch.key_index].view(B, M, H, D).transpose(1, 2)
            Vh = Vv[batch.key_index].view(B, M, H, D).transpose(1, 2)
            scores = Qh @ Kh.transpose(2, 3) + batch.key_mask.view(B, 1, 1, M)
        mixed = (torch.softmax(scores, -1) @ Vh).transpose(1, 2).reshape(B * V, H * D)
        return self.linear(mixed, "attention.o")

    def forward(self, batch, ts):
        p = self.edge_conv(batch.point_in, batch.knn, "point.ec1")
        p = self.edge_conv(p, batch.knn, "point.ec2")
        cells = torch.segment_reduce(p.index_select(0, batch.by_cell), "max", lengths=batch.cell_sizes)
        keys = torch.cat([cells, batch.cell_centres], 1)
        q = self.edge_conv(batch.template_in, ts.mesh[0], "template.ec")
        fused = self.layer_norm(q + self.attention(q, keys, batch), "attention.norm")
        h = self.edge_conv(fused, ts.mesh[0], "fuse.ec")
        skips = []
        for l in range(self.L):
            if l > 0:
                h = ts.pool[l - 1](h)
            h = F.leaky_relu(self.layer_norm(self.geo_conv(h, ts.gate[l], f"unet.enc{l}"), f"unet.enc{l}.norm"), SLOPE)
            skips.append(h)
        for l in range(self.L - 2, -1, -1):
            h = ts.unpool[l](h)
            h = torch.cat([h, skips[l]], 1)
            h = F.leaky_relu(self.layer_norm(self.geo_conv(h, ts.gate[l], f"unet.dec{l}"), f"unet.dec{l}.norm"), SLOPE)
        return self.edge_conv(h, ts.mesh[0], "head", act=False, norm=False)


def displacement_loss(d, target):
    """Paper eq. 3: mean |d_hat - d| + mean (d_hat - d)^2."""
    e = d - target
    return e.abs().mean() + (e * e).mean()


# --- setup ------------------------------------------------------------------------------------

def build(path, batching):
    a = read_arrays(path)
    cfg = {"config": [int(v) for v in a["config"].ravel()], "unet_widths": a["config.unet_widths"].ravel().tolist()}
    sigma = a["config.sigma_factor"].ravel().tolist()
    L = cfg["config"][6]
    model = Model(cfg)
    ours = {k[len("weight."):]: v for k, v in a.items() if k.startswith("weight.")}
    names = list(model.shapes)
    assert names == list(ours), f"parameter names/order differ:\n{names}\n{list(ours)}"
    for n, p in model.named():
        assert tuple(p.shape) == ours[n].shape, f"{n}: {tuple(p.shape)} vs {ours[n].shape}"
        with torch.no_grad():
            p.copy_(torch.from_numpy(ours[n].copy()))
    count = sum(p.numel() for p in model.parameters())
    assert count == sum(v.size for v in ours.values())
    samples = sorted({int(k.split(".")[1]) for k in a if k.startswith("sample.")})
    O = cfg["config"][0]
    V0 = a["template.0.V"]
    if batching == "batched":
        batches = [Batch(a, samples, O, V0)]
        structure = TemplateStructure(a, sigma, L, len(samples))
    else:
        batches = [Batch(a, [s], O, V0) for s in samples]
        structure = TemplateStructure(a, sigma, L, 1)
    return a, model, batches, structure, count, len(samples)


def gradients(model, batches, ts, num_samples):
    """Forward + backward of the whole batch into .grad (mean loss over the samples); returns the loss."""
    total = 0.0
    for b in batches:
        loss = displacement_loss(model(b, ts), b.target) * (b.size / num_samples)
        loss.backward()
        total += loss.item()
    return total


def check(path):
    torch.set_num_threads(1)
    worst = 0.0
    for batching in ("per-sample", "batched"):
        a, model, batches, ts, count, B = build(path, batching)
        print(f"{batching}: {count} parameters (engine: {sum(v.size for k, v in a.items() if k.startswith('weight.'))})")
        if batching == "per-sample":
            with torch.no_grad():
                out = model(batches[0], ts).numpy()
            ref = a["reference.output0"]
            err = np.abs(out - ref).max() / np.abs(ref).max()
            print(f"  sample 0 output: max |difference| / max |output| = {err:.2e}")
            assert err < 1e-4, "outputs differ"
        model.zero_grad(set_to_none=True)
        loss = gradients(model, batches, ts, B)
        ref_loss = float(a["reference.loss"][0, 0])
        print(f"  first-step loss {loss:.7f}, engine {ref_loss:.7f}")
        assert abs(loss - ref_loss) < 1e-5 * max(1.0, abs(ref_loss)), "losses differ"
        # attention.k.bias has a zero gradient in exact arithmetic (it adds q . b_k to all of a
        # query's scores, which the softmax ignores): errors are relative to the larger of the
        # parameter's gradient norm and 1e-4 x the largest one.
        floor = 1e-4 * max(np.linalg.norm(a["reference.grad." + n]) for n in model.shapes)
        for n, p in model.named():
            g, r = p.grad.numpy(), a["reference.grad." + n]
            rel = np.linalg.norm(g - r) / max(np.linalg.norm(r), floor)
            worst = max(worst, rel)
            assert rel < 1e-3, f"gradient of {n} differs: relative L2 error {rel:.2e}"
        print(f"  gradients: worst relative L2 error over the {len(model.shapes)} parameters {worst:.2e}")
    print("parity: ok")


def time_steps(path, threads, steps, warmup, batching):
    torch.set_num_threads(threads)
    rss_start = peak_rss_mb()
    a, model, batches, ts, count, B = build(path, batching)
    del a
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)

    def step():
        opt.zero_grad(set_to_none=True)
        loss = gradients(model, batches, ts, B)
        opt.step()
        return loss

    first = last = 0.0
    for _ in range(warmup):
        first = step()
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        last = step()
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"engine=pytorch-{torch.__version__}/{batching} threads={threads} steps={steps} "
          f"ms_per_step={1e3 * seconds / steps:.1f} cpu_ms_per_step={1e3 * cpu / steps:.1f} samples_per_s={B * steps / seconds:.1f} "
          f"peak_rss_mb={peak_rss_mb():.0f} rss_before_model_mb={rss_start:.0f} params={count} "
          f"loss_first={first:.6f} loss_last={last:.6f}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=["check", "time"])
    ap.add_argument("file")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--batching", choices=["batched", "per-sample"], default="batched")
    args = ap.parse_args()
    if args.mode == "check":
        check(args.file)
    else:
        time_steps(args.file, args.threads, args.steps, args.warmup, args.batching)


if __name__ == "__main__":
    main()
