#!/usr/bin/env python3
"""Ranks a retrieval dump (glvl-bench --dump-retrieval) with FAISS's indexes and prints, as a
Markdown table, how each compares with the exact scan glvl makes of the same rows.

    build/bench/glvl-bench --region --only 'scale-1936x:sift$' --dump-retrieval /tmp/dump
    /usr/bin/python3 bench/retrieval_study.py /tmp/dump/scale-1936x-sift
    /usr/bin/python3 bench/retrieval_study.py /tmp/dump/scale-1936x-sift --only PQ128 IVF1024

For each index: its bytes a patch, its build time (training and adding every patch), the time of
one query searched alone (as a frame is), and, for the best `shortlist` patches it returns
(frames.json's: the 100 glvl re-ranks by the whole descriptors):
  - the share of the exact scan's best `shortlist` it finds;
  - the frames whose right patch (one holding the frame's centre truth) is among them;
  - the frames whose final top 5 (glvl's ranking after the re-ranking, frames.json) is among them,
    i.e. whose re-ranked top 5 would stay the same; and the same when the index returns 1,000
    patches and the best `shortlist` of those are kept by their exact scores.
The last column is what retrieval recall and the fixes depend on (bench/README.md, "Region: why
the reduced rows are scanned exactly").

Needs NumPy and Debian's FAISS for Python (python3-faiss, FAISS 1.7.3: `make retrieval-study`
installs it); Debian's python3, hence /usr/bin/python3 where another python3 is first on PATH.
"""
import argparse
import json
import os
import sys
import time

try:
    import faiss
    import numpy as np
except ImportError as error:
    sys.exit(f"retrieval_study.py: {error}: needs NumPy and FAISS for Python (apt-get install "
             "python3-numpy python3-faiss; make retrieval-study installs them) and Debian's "
             "/usr/bin/python3")


def load(folder):
    """The dump's patches (memory-mapped), queries and frames.json."""
    for name in ("patches.npy", "queries.npy", "frames.json"):
        if not os.path.exists(os.path.join(folder, name)):
            sys.exit(f"retrieval_study.py: {folder} has no {name}: not a glvl-bench "
                     "--dump-retrieval folder")
    patches = np.load(os.path.join(folder, "patches.npy"), mmap_mode="r")
    queries = np.load(os.path.join(folder, "queries.npy"))
    with open(os.path.join(folder, "frames.json")) as f:
        info = json.load(f)
    if patches.shape != (info["patches"], info["dims"]) or queries.shape != (
            len(info["frames"]), info["dims"]):
        sys.exit(f"retrieval_study.py: {folder}: patches.npy {patches.shape} and queries.npy "
                 f"{queries.shape} do not match frames.json ({info['patches']} patches, "
                 f"{len(info['frames'])} frames, {info['dims']} values)")
    return np.ascontiguousarray(patches), queries, info


def indexes(dims, count):
    """(name, bytes a patch, a function making the untrained index, search parameters to try)."""
    ip = faiss.METRIC_INNER_PRODUCT
    sq = faiss.ScalarQuantizer

    def pq(m):
        def make():
            index = faiss.IndexPQ(dims, m, 8, ip)
            index.do_polysemous_training = False  # glvl never searches by Hamming distance
            return index
        return make

    def ivf(nlist):
        return lambda: faiss.IndexIVFFlat(faiss.IndexFlatIP(dims), dims, nlist, ip)

    def hnsw():
        index = faiss.IndexHNSWFlat(dims, 16, ip)
        index.hnsw.efConstruction = 40
        return index

    rows = [
        ("Flat", 4 * dims, lambda: faiss.IndexFlatIP(dims), [None]),
        ("SQ8", dims, lambda: faiss.IndexScalarQuantizer(dims, sq.QT_8bit, ip), [None]),
        ("PQ128", 128, pq(128), [None]),
        ("PQ64", 64, pq(64), [None]),
        ("IVF256,Flat", 4 * dims + 8, ivf(256), [("nprobe", 16), ("nprobe", 64)]),
        ("IVF1024,Flat", 4 * dims + 8, ivf(1024), [("nprobe", 32), ("nprobe", 128)]),
        ("HNSW16,Flat", 4 * dims + 128, hnsw, [("efSearch", 256), ("efSearch", 1024)]),
        ("binary (sign bits)", dims // 8, None, [None]),
    ]
    return [row for row in rows if count >= 4 * 1024 or not row[0].startswith("IVF1024")]


def search(index, queries, k, binary):
    """Best-first patch ids (queries x k) and the mean time of a query searched alone."""
    data = np.packbits(queries > 0, axis=1) if binary else queries
    start = time.perf_counter()
    for i in range(len(data)):
        index.search(data[i:i + 1], k)
    alone = (time.perf_counter() - start) / max(1, len(data))
    return index.search(data, k)[1], alone


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dump", help="a glvl-bench --dump-retrieval folder (DIR/<scene>-<method>)")
    parser.add_argument("--only", nargs="+", default=[],
                        help="only the indexes whose name starts with one of these")
    parser.add_argument("--train", type=int, default=16384,
                        help="patches the trained indexes learn from (IVF: at least 39 per list)")
    args = parser.parse_args()
    patches, queries, info = load(args.dump)
    frames = info["frames"]
    shortlist = info["shortlist"] or 100
    rng = np.random.default_rng(1)

    # The exact scan (glvl's: every row scored), and its figures as the reference.
    scores = queries @ patches.T
    exact = np.argsort(-scores, axis=1)[:, :shortlist]
    truth = [set(f["truth_patches"]) for f in frames]
    top5 = [set(f["ranked"][:5]) for f in frames]
    described = [i for i, f in enumerate(frames) if np.any(queries[i]) and f["ranked"]]

    def figures(found):
        """Exact best found, right patch in, top 5 kept (over the described frames)."""
        return (np.mean([len(set(found[i][:shortlist]) & set(exact[i])) / shortlist
                         for i in described]),
                sum(bool(truth[i] & set(found[i][:shortlist])) for i in described),
                sum(top5[i] <= set(found[i][:shortlist]) for i in described))

    def rescored(found):
        """The best `shortlist` of `found` by their exact scores."""
        return [found[i][np.argsort(-scores[i, found[i]])][:shortlist] for i in range(len(found))]

    n = len(described)
    sorted_scores = -np.sort(-scores[described], axis=1)
    print(f"# {info['row']}: {info['patches']} patches of {info['dims']} values "
          f"({'reduced' if info['reduced'] else 'whole'}), {len(frames)} frames ({n} described), "
          f"FAISS {faiss.__version__} on {faiss.omp_get_max_threads()} threads\n")
    print(f"Scores of a frame's query (medians over the frames): best "
          f"{np.median(sorted_scores[:, 0]):.3f}, {shortlist}th {np.median(sorted_scores[:, shortlist - 1]):.3f}, "
          f"the right patch's {np.median([scores[i, list(truth[i])].max() for i in described if truth[i]]):.3f}; "
          f"all patches: median {np.median(sorted_scores):.3f}, standard deviation "
          f"{np.median(scores[described].std(axis=1)):.3f} (1/sqrt(dims) = {1 / np.sqrt(info['dims']):.3f})\n")
    print(f"| index | bytes a patch | build (s) | a query alone (ms) | exact best {shortlist} found | "
          f"right patch in {shortlist} | top 5 kept | top 5 kept, 1,000 re-scored |")
    print("|---|--:|--:|--:|--:|--:|--:|--:|")
    start = time.perf_counter()
    for i in described:
        np.argpartition(-(patches @ queries[i]), shortlist)[:shortlist]
    alone = (time.perf_counter() - start) / max(1, n)
    found, right, kept = figures(exact)
    print(f"| exact scan (NumPy, float; glvl scans byte rows) | {info['dims']} | 0 | "
          f"{1000 * alone:.1f} | 100% | {right}/{n} | {kept}/{n} | |", flush=True)
    train = patches[rng.choice(len(patches), min(len(patches), args.train), replace=False)]
    for name, size, make, params in indexes(info["dims"], len(patches)):
        if args.only and not any(name.startswith(o) for o in args.only):
            continue
        start = time.perf_counter()
        if make is None:  # sign bits in FAISS's Hamming index
            index = faiss.IndexBinaryFlat(info["dims"])
            index.add(np.packbits(patches > 0, axis=1))
        else:
            index = make()
            if not index.is_trained:
                nlist = getattr(index, "nlist", 0)
                sample = train if len(train) >= 39 * nlist else patches[
                    rng.choice(len(patches), min(len(patches), 39 * nlist), replace=False)]
                index.train(sample)
            index.add(patches)
        built = time.perf_counter() - start
        for param in params:
            label = name
            if param:
                setattr(index if param[0] == "nprobe" else index.hnsw, param[0], param[1])
                label += f" {param[0]} {param[1]}"
            ids, alone = search(index, queries, shortlist, make is None)
            wide, _ = search(index, queries, 1000, make is None)
            found, right, kept = figures(ids)
            kept_wide = figures(rescored(wide))[2]
            print(f"| {label} | {size} | {built:.0f} | {1000 * alone:.1f} | {100 * found:.0f}% | "
                  f"{right}/{n} | {kept}/{n} | {kept_wide}/{n} |", flush=True)


if __name__ == "__main__":
    main()
