"""Retrieval sanity check on the held-out turku test region (tiles 00-05), map at 1 m/px.

Database: the whole turku mosaic (all 15 tiles, as glvl-bench gives the localizer) read at 1 m/px
and up-sampled x2 to the index resolution 0.5 m/px (glvl's index.upsample = 2), cut into
304 x 304 px patches (152 m) every 150 px (75 m). Queries: simulated views whose centre lies in
the test tiles 00-05 (never trained on), read from the native 0.134 m/px map at 0.5 m/px, 320 x 256,
heading within +-data.MAX_ROTATION_DEG of the map's up (as the localizer turns frames), scale
0.8-1.25, a few degrees of tilt and the frame image effects of data.py.
A query is retrieved at k when one of its top-k patches (cosine similarity of the GeM-pooled,
L2-normalised global descriptors) contains the query centre.

Local matching: (map patch, view) pairs of data.py (192 px, 0.25-0.8 m/px, the same headings) drawn
from the test tiles only; 500 features each, mutual nearest neighbours, a match is correct within
3 px of the known warp, homography_ok = RANSAC (3 px) homography with mean corner error < 5 px.
SIFT (RootSIFT, 500) is the classical reference.

    PYTHONPATH=build/bindings/python build/train-venv/bin/python plugins/dnn/training/evaluate.py
"""

import argparse
import json
import os
import sys

import cv2
import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import data  # noqa: E402
from contract import GEM_EPS  # noqa: E402
from model import build_model  # noqa: E402

ROOT = data.ROOT
ALL_TILES = [f"{i:02d}" for i in range(15)]
INDEX_MPP = 0.5
PATCH, STRIDE = 304, 150


def view_homography(rng, w, h, region):
    """H_region_from_view: a w x h view about the centre of a region x region image."""
    theta = np.radians(rng.uniform(-data.MAX_ROTATION_DEG, data.MAX_ROTATION_DEG))
    s = np.exp(rng.uniform(np.log(0.8), np.log(1.25)))
    rot = np.array([[np.cos(theta), -np.sin(theta), 0], [np.sin(theta), np.cos(theta), 0],
                    [0, 0, 1]]) @ np.diag([s, s, 1.0])
    proj = np.eye(3)
    proj[2, :2] = rng.uniform(-0.0008, 0.0008, 2)
    to_view_centre = np.array([[1, 0, -(w - 1) / 2], [0, 1, -(h - 1) / 2], [0, 0, 1.0]])
    to_region = np.array([[1, 0, (region - 1) / 2], [0, 1, (region - 1) / 2], [0, 0, 1.0]])
    return to_region @ rot @ proj @ to_view_centre


def build_queries(full, n, seed, w=320, h=256):
    """Views centred in the test tiles; returns (grays, centres in metres of the mosaic)."""
    import glvl
    test = glvl.GeoMap.from_tiles(data.write_tile_csv(
        data.TEST_TILES, os.path.join(ROOT, "build", "train_cache", "test_tiles.csv")))
    e = test.extent.to_dict()
    corners = full.wgs84_to_pixels(np.array([[e["max_lat"], e["min_lon"]], [e["min_lat"], e["max_lon"]]]))
    (x0, y0), (x1, y1) = corners
    margin = 60.0 / full.resolution  # keep the centre 60 m inside the test region
    rng = np.random.default_rng(seed)
    region = 480
    grays, centres = [], []
    while len(grays) < n:
        cx, cy = rng.uniform(x0 + margin, x1 - margin), rng.uniform(y0 + margin, y1 - margin)
        img, mask = data.read_region(full, cx, cy, region, INDEX_MPP)
        H = view_homography(rng, w, h, region)
        flags = cv2.WARP_INVERSE_MAP
        view = cv2.warpPerspective(img, H, (w, h), flags=cv2.INTER_LINEAR | flags)
        valid = cv2.warpPerspective(mask, H, (w, h), flags=cv2.INTER_NEAREST | flags) > 0
        if valid.mean() < 0.95:
            continue
        view = data.photometric(rng, view, 1.0)
        grays.append(cv2.cvtColor(view, cv2.COLOR_BGR2GRAY))
        centres.append((cx * full.resolution, cy * full.resolution))
    return grays, np.array(centres)


def build_database(full):
    """1 m/px map up-sampled to 0.5 m/px, cut into patches; (grays, centres in metres)."""
    coarse = (int(round(full.width * full.resolution)), int(round(full.height * full.resolution)))
    img, mask = full.read_patch(0, 0, full.width, full.height, coarse)
    size = (coarse[0] * 2, coarse[1] * 2)
    gray = cv2.resize(cv2.cvtColor(img[:, :, :3], cv2.COLOR_BGR2GRAY), size,
                      interpolation=cv2.INTER_LINEAR)
    mask = cv2.resize(mask, size, interpolation=cv2.INTER_NEAREST)
    grays, centres = [], []
    for y in range(0, size[1] - PATCH + 1, STRIDE):
        for x in range(0, size[0] - PATCH + 1, STRIDE):
            if (mask[y:y + PATCH, x:x + PATCH] > 0).mean() < 0.5:
                continue
            grays.append(gray[y:y + PATCH, x:x + PATCH])
            centres.append(((x + PATCH / 2) * INDEX_MPP, (y + PATCH / 2) * INDEX_MPP))
    return grays, np.array(centres)


def describe(net, grays, imagenet_features=False):
    out = []
    with torch.no_grad():
        for g in grays:
            x = torch.from_numpy(g.astype(np.float32) / 255.0)[None, None]
            if imagenet_features:  # untrained: ImageNet features before the new projection
                f = net.retrieval[:-3](net.encoder(x)).clamp(min=0)
                p = 3.0
                v = f.clamp(min=GEM_EPS).pow(p).mean(dim=(2, 3)).pow(1 / p)
                out.append(F.normalize(v, dim=1)[0].numpy())
            else:
                out.append(net.forward_global(x)[0].numpy())
    return np.stack(out)


def recall(q, db, qc, dbc, ks=(1, 5, 10)):
    sim = q @ db.T
    order = np.argsort(-sim, axis=1)
    inside = (np.abs(qc[:, None, :] - dbc[None, :, :]) < PATCH * INDEX_MPP / 2).all(-1)
    return {f"recall@{k}": float(np.mean([inside[i, order[i, :k]].any() for i in range(len(q))]))
            for k in ks}


def local_features(net, gray, mask):
    """glvl detector: the reference post-processing of train.py (that of the C++ plugin)."""
    from postprocess import postprocess
    with torch.no_grad():
        semi, desc = net.forward_local(torch.from_numpy(gray.astype(np.float32) / 255.0)[None, None])
    kps, descs = postprocess(semi[0].numpy(), desc[0].numpy(), max_features=100000)
    keep = mask[kps[:, 1].astype(int), kps[:, 0].astype(int)] > 0
    return kps[keep][:500, :2], descs[keep][:500]


def sift_features(gray, mask):
    sift = cv2.SIFT_create(500)
    kp, d = sift.detectAndCompute(gray, mask)
    if d is None:
        return np.zeros((0, 2), np.float32), np.zeros((0, 128), np.float32)
    d = np.sqrt(d / np.maximum(d.sum(1, keepdims=True), 1e-12))  # RootSIFT, as glvl's sift
    return np.array([k.pt for k in kp], np.float32), d.astype(np.float32)


def match_pair(f_a, f_b, H_b_from_a, side):
    """Mutual nearest neighbours; correct within 3 px; homography (RANSAC 3 px) corner error."""
    (pa, da), (pb, db) = f_a, f_b
    if len(pa) < 4 or len(pb) < 4:
        return 0, 0, False
    dist = ((da[:, None, :] - db[None, :, :]) ** 2).sum(-1)
    ab, ba = dist.argmin(1), dist.argmin(0)
    ia = np.nonzero(ba[ab] == np.arange(len(pa)))[0]
    if len(ia) < 4:
        return len(ia), 0, False
    src, dst = pa[ia], pb[ab[ia]]
    proj = cv2.perspectiveTransform(src.reshape(-1, 1, 2).astype(np.float64), H_b_from_a).reshape(-1, 2)
    correct = int((np.linalg.norm(proj - dst, axis=1) < 3).sum())
    H, _ = cv2.findHomography(src, dst, cv2.RANSAC, 3.0)
    ok = False
    if H is not None:
        c = np.array([[0, 0], [side, 0], [side, side], [0, side]], np.float64).reshape(-1, 1, 2)
        err = np.linalg.norm(cv2.perspectiveTransform(c, H) - cv2.perspectiveTransform(c, H_b_from_a),
                             axis=2).mean()
        ok = err < 5
    return len(ia), correct, ok


def local_eval(n, seed):
    """Matching on n (map patch, view) pairs of data.py drawn from the test tiles 00-05."""
    import glvl
    test = glvl.GeoMap.from_tiles(data.write_tile_csv(
        data.TEST_TILES, os.path.join(ROOT, "build", "train_cache", "test_tiles.csv")))
    rng = np.random.default_rng(seed)
    # Offsets up to 15% as before training views moved up to 25%: the same kind of test pairs.
    return [data.make_sample(rng, [test], np.ones(1), max_offset=0.15) for _ in range(n)]


def local_scores(pairs, features):
    m = c = ok = 0
    for s in pairs:
        fa = features(s["patch"], np.full_like(s["patch"], 255))
        fb = features(s["view"], s["vvalid"] * 255)
        a, b, h = match_pair(fa, fb, s["H"].astype(np.float64), s["patch"].shape[0])
        m, c, ok = m + a, c + b, ok + h
    n = len(pairs)
    return {"matches": m / n, "correct": c / n, "precision": c / max(m, 1), "homography_ok": ok / n}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--queries", type=int, default=200)
    ap.add_argument("--seed", type=int, default=123)
    ap.add_argument("--train-dir", default=os.path.join(ROOT, "build", "train"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--output", default="")
    ap.add_argument("--pairs", type=int, default=100, help="local-matching pairs from the test tiles")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    import glvl
    full = glvl.GeoMap.from_tiles(data.write_tile_csv(
        ALL_TILES, os.path.join(ROOT, "build", "train_cache", "all_tiles.csv")))
    db_gray, db_c = build_database(full)
    q_gray, q_c = build_queries(full, args.queries, args.seed)
    results = {"database_patches": len(db_gray), "queries": len(q_gray)}
    pairs = local_eval(args.pairs, args.seed)
    results["local: sift (RootSIFT 500)"] = r = local_scores(pairs, sift_features)
    print(f"{'local: sift':22s} " + "  ".join(f"{k} {v:.3f}" for k, v in r.items()), flush=True)
    models = [("imagenet (untrained)", None, False)]
    for name in ("glvl_joint", "glvl_separate"):
        path = os.path.join(args.train_dir, f"{name}.pt")
        if os.path.exists(path):
            models.append((name, path, name.endswith("separate")))
    for label, path, separate in models:
        torch.manual_seed(args.seed)  # the untrained model's new heads: the same every run
        net = build_model(separate=separate, pretrained=path is None).eval()
        if path:
            net.load_state_dict(torch.load(path, map_location="cpu"))
        r = recall(describe(net, q_gray, path is None), describe(net, db_gray, path is None), q_c, db_c)
        results[label] = r
        print(f"{label:22s} " + "  ".join(f"{k} {v:.3f}" for k, v in r.items()), flush=True)
        r = local_scores(pairs, lambda g, m: local_features(net, g, m))
        results["local: " + label] = r
        print(f"{'local: ' + label:22s} " + "  ".join(f"{k} {v:.3f}" for k, v in r.items()), flush=True)
    if args.output:
        with open(args.output, "w") as f:
            json.dump(results, f, indent=1)
    print(json.dumps(results))


if __name__ == "__main__":
    main()
