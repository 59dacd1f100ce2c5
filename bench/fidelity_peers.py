#!/usr/bin/python3
"""Runs the fidelity judge ../shared/peers/peer_fidelity.py over the organ placements that
bench_fidelity --out DIR wrote, and makes the table of docs/fidelity.md (bench/run_fidelity.sh
calls it; run with /usr/bin/python3).

  fidelity_peers.py peers DIR [--cache C] [--peer P] [--torch-iterations N] [--match REGEX]
      the peer's own rows (mc, slicer, torch3d) per placement, cached in C by the hashes of the
      mask and the truth (the PyTorch3D row takes ~1-2 minutes a mask and does not depend on
      pelvimesh's code)
  fidelity_peers.py judge DIR [--peer P]
      pelvimesh's surfaces of every placement (DIR/<organ>/p<k>/<method>.stl) judged by the peer
      (--torch-iterations 0), into DIR/<organ>/p<k>/judged.json
  fidelity_peers.py table DIR [--cache C] [--methods a,b,...]
      markdown: per group of organs, each method's mean and worst over organs and placements
      of the mean symmetric distance, HD95, native DSC, and time
"""
import argparse, glob, hashlib, json, os, re, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
# ../shared/peers beside the project (the project's root is HERE/..), as run_fidelity.sh finds
# ../shared/data; PELVIMESH_SHARED_DATA (that data folder) moves both.
_SHARED_DATA = os.environ.get('PELVIMESH_SHARED_DATA', os.path.join(HERE, '..', '..', 'shared', 'data'))
DEFAULT_PEER = os.path.normpath(os.path.join(_SHARED_DATA, '..', 'peers', 'peer_fidelity.py'))


def placements(root):
    """Case directories: the real organs first, then placement-major (every phantom organ's p0
    first), so a partial run covers every organ."""
    dirs = sorted(glob.glob(os.path.join(root, '*', 'p*')))
    real = lambda d: not os.path.basename(os.path.dirname(d)).startswith('hra_')
    return sorted(dirs, key=lambda d: (real(d), int(os.path.basename(d)[1:]), d))


def meta(d):
    with open(os.path.join(d, 'meta.json')) as f:
        return json.load(f)


def digest(path):
    with open(path, 'rb') as f:
        return hashlib.sha256(f.read()).hexdigest()[:20]


def cache_path(cache, d, torch_iterations):
    m = meta(d)
    key = f'{digest(os.path.join(d, "mask.nii.gz"))}_{m["label"]}_{digest(os.path.join(d, "truth.stl"))}_t{torch_iterations}'
    return os.path.join(cache, key + '.json')


def run_peer(peer, d, out, torch_iterations, candidates=()):
    m = meta(d)
    cmd = ['/usr/bin/python3', peer, os.path.join(d, 'mask.nii.gz'), '--truth', os.path.join(d, 'truth.stl'),
           '--label', str(m['label']), '--torch-iterations', str(torch_iterations), '--json', out + '.tmp']
    for name, path in candidates:
        cmd += ['--candidate', f'{name}={path}']
    env = dict(os.environ, OMP_NUM_THREADS='1', MKL_NUM_THREADS='1')
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f'{d}: peer_fidelity.py failed: {r.stderr.strip()}')
    os.replace(out + '.tmp', out)


def cmd_peers(a):
    os.makedirs(a.cache, exist_ok=True)
    todo = [d for d in placements(a.dir) if re.search(a.match, d)]
    for n, d in enumerate(todo):
        out = cache_path(a.cache, d, a.torch_iterations)
        if os.path.exists(out):
            continue
        print(f'[{n + 1}/{len(todo)}] {d}', flush=True)
        run_peer(a.peer, d, out, a.torch_iterations)


def cmd_judge(a):
    todo = [d for d in placements(a.dir) if re.search(a.match, d)]
    for n, d in enumerate(todo):
        with open(os.path.join(d, 'ours.json')) as f:
            ours = json.load(f)
        names = {os.path.splitext(os.path.basename(p))[0]: p for p in glob.glob(os.path.join(d, '*.stl'))}
        cands = []
        for method in ours:
            fname = ''.join(c if c.isalnum() or c == '+' else '_' for c in method).rstrip('_')
            cands.append((method.replace(' ', '_'), names[fname]))
        print(f'[{n + 1}/{len(todo)}] {d}', flush=True)
        run_peer(a.peer, d, os.path.join(d, 'judged.json'), 0, cands)


def cmd_table(a):
    groups = {}   # group -> method -> list of rows
    order = []
    for d in placements(a.dir):
        m = meta(d)
        g = m['group']
        if g not in groups:
            groups[g] = {}; order.append(g)
        rows = {}
        peer_file = cache_path(a.cache, d, a.torch_iterations)
        if os.path.exists(peer_file):
            with open(peer_file) as f:
                peer_rows = json.load(f)['rows']
            for k, label in (('mc', 'marching cubes (VTK)'), ('slicer', '3D Slicer default'), ('torch3d', 'PyTorch3D recipe')):
                if k in peer_rows:
                    rows[label] = peer_rows[k]
        judged = os.path.join(d, 'judged.json')
        ours = os.path.join(d, 'ours.json')
        if os.path.exists(judged) and os.path.exists(ours):
            with open(judged) as f:
                jr = json.load(f)['rows']
            with open(ours) as f:
                times = json.load(f)
            for method, t in times.items():
                r = dict(jr[method.replace(' ', '_')]); r['seconds'] = t['seconds']
                rows[method] = r
            # Where the PyTorch3D peer did not run, the judge's own rows give VTK's marching cubes
            # and the Slicer pipeline (the same code, run with --torch-iterations 0).
            for k, label in (('mc', 'marching cubes (VTK)'), ('slicer', '3D Slicer default')):
                if label not in rows and k in jr:
                    rows[label] = jr[k]
        for name, r in rows.items():
            groups[g].setdefault(name, []).append(r)
    wanted = a.methods.split(',') if a.methods else None
    for g in order:
        print(f'\n### {g}\n')
        print('| method | placements | mean dist (mm) | worst | HD95 (mm) | worst | native DSC | worst | time (s) |')
        print('|---|---|---|---|---|---|---|---|---|')
        names = list(groups[g])
        if wanted:
            names = [n for n in wanted if n in groups[g]]
        for name in names:
            v = groups[g][name]
            mean = lambda k: sum(r[k] for r in v) / len(v)
            secs = [r['seconds'] for r in v if r.get('seconds') is not None]
            t = f'{sum(secs) / len(secs):.2f}' if secs else '-'
            print(f'| {name} | {len(v)} | {mean("mssd_mm"):.3f} | {max(r["mssd_mm"] for r in v):.3f} | '
                  f'{mean("hd95_mm"):.3f} | {max(r["hd95_mm"] for r in v):.3f} | {mean("native_dsc"):.4f} | '
                  f'{min(r["native_dsc"] for r in v):.4f} | {t} |')


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('mode', choices=['peers', 'judge', 'table'])
    ap.add_argument('dir')
    ap.add_argument('--cache', default=None)
    ap.add_argument('--peer', default=DEFAULT_PEER)
    ap.add_argument('--torch-iterations', type=int, default=2000)
    ap.add_argument('--methods', default='')
    ap.add_argument('--match', default='.', help='peers, judge: only the case folders matching this regular expression')
    a = ap.parse_args()
    if a.cache is None:
        a.cache = os.path.join(a.dir, '..', 'peer_cache')
    if not os.path.exists(a.peer):
        sys.exit(f'{a.peer}: the fidelity judge is missing (--peer PATH)')
    {'peers': cmd_peers, 'judge': cmd_judge, 'table': cmd_table}[a.mode](a)


if __name__ == '__main__':
    main()
