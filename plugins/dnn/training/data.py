"""Training pairs (map patch, simulated drone view) with a known homography and keypoint labels.

Maps (read through glvl.GeoMap, so resampling and the no-data mask are glvl's own):
  - turku satellite tiles 06, 08, 11, 12, 13, 14 only (a tile-set CSV listing just those; the
    tiles 00-05 are the test region and are never opened here), 0.134 m/px;
  - the brighton OpenDroneMap orthophoto, 0.5 m/px.

A sample is a P x P map patch read at a random resolution r (0.25-0.8 m/px, the index resolutions
glvl uses for maps of 0.13-1.6 m/px), optionally made coarser (down- and up-sampled: a worse map),
and a P x P "view" of the same ground: a known homography of the surrounding map region (rotation
within +-MAX_ROTATION_DEG, scale 0.75-1.33, perspective of a few degrees of tilt, centre offset
up to MAX_VIEW_OFFSET of P) followed by the image effects of glvl's simulator (exposure, gamma,
white balance, saturation, soft shadows, vignetting, defocus or motion blur, sensor noise, JPEG).
The glvl Python module exposes the simulator only as whole flights (frames + poses), without the
per-frame map homography a SuperPoint-style loss needs, so the geometry is drawn here directly
and is exact by construction.

Keypoint labels are distilled from Shi-Tomasi corners (see `corner_labels`). Each sample also
carries a neighbour patch, a hard negative for the triplet loss (see `neighbour_patch`).
Everything is drawn from one seeded numpy Generator; the cache is a single .npz.
"""

import csv
import os

import cv2
import numpy as np

from contract import CELL

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
# The shared data folder (turku/tiles): $GLVL_DATA, else ../shared/data beside the repository, as
# glvl-bench's --data.
DEFAULT_DATA = os.environ.get("GLVL_DATA") or os.path.join(os.path.dirname(ROOT), "shared", "data")
TRAIN_TILES = ["06", "08", "11", "12", "13", "14"]
TEST_TILES = ["00", "01", "02", "03", "04", "05"]  # never used for training
BRIGHTON_MAP = os.path.join(ROOT, "data", "brighton", "map", "odm_orthophoto.tif")

PATCH = 192  # training crop side (pixels)
# Views are turned at most this far from the map's up. The models are not rotation invariant, so
# the localizer turns every frame to the map's up before they see it: by its heading (a compass
# error of a few degrees) or, without one, in 45 degree steps (at most 22.5 degrees off). Training
# on every heading instead spends the small heads on an invariance they never need (the first
# models were trained so: about one correct match per pair).
MAX_ROTATION_DEG = 25.0
# Context read around the patch so that views show ground beyond its border (a view offset by a
# quarter side, turned and enlarged, reaches about this far).
MARGIN = 64
# A view's centre lies up to this fraction of the patch side from the patch centre, per axis. A glvl
# index's patches overlap by half, so every frame centre lies within a quarter side of the nearest
# patch centre, and recall@1 is decided among patches that hold it and neighbours that do not.
MAX_VIEW_OFFSET = 0.25


def turku_tiles(data_dir=DEFAULT_DATA):
    """The turku tile set's folder; a clear error when the shared data is not there."""
    tiles = os.path.join(data_dir, "turku", "tiles")
    if not os.path.exists(os.path.join(tiles, "map.csv")):
        raise SystemExit(f"data.py: no turku tile set at {tiles} (map.csv); pass --data or set "
                         "GLVL_DATA to the shared data folder")
    return tiles


def write_tile_csv(tiles, path, data_dir=DEFAULT_DATA):
    """A tile-set CSV (glvl format) listing only `tiles` of the turku set, with absolute paths."""
    folder = turku_tiles(data_dir)
    with open(os.path.join(folder, "map.csv")) as f:
        rows = list(csv.reader(f))
    keep = [rows[0]] + [[os.path.join(folder, r[0].strip().strip('"'))] + r[1:]
                        for r in rows[1:] if any(f"sat_map_{t}.png" in r[0] for t in tiles)]
    assert len(keep) == len(tiles) + 1, f"tiles {tiles} not all in map.csv"
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows(keep)
    return path


def open_maps(cache_dir, tiles=TRAIN_TILES, brighton=True, data_dir=DEFAULT_DATA):
    """The training maps as glvl.GeoMap: the turku `tiles` (none: no turku map), then brighton."""
    import glvl
    maps = []
    if tiles:
        csv_path = write_tile_csv(tiles, os.path.join(cache_dir, "tiles.csv"), data_dir)
        maps.append(glvl.GeoMap.from_tiles(csv_path))
    if brighton:
        maps.append(glvl.GeoMap(os.path.abspath(BRIGHTON_MAP)))
    return maps


def read_region(geo_map, cx, cy, side_px, mpp):
    """side_px x side_px BGR image + mask centred on map pixel (cx, cy), at mpp metres/pixel."""
    src = geo_map.resolution
    w = int(round(side_px * mpp / src))
    x0, y0 = int(round(cx - w / 2)), int(round(cy - w / 2))
    img, mask = geo_map.read_patch(x0, y0, w, w, (side_px, side_px))
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    return img[:, :, :3], mask


def centred(c):
    return np.array([[1, 0, c], [0, 1, c], [0, 0, 1]], np.float64)


def random_view_homography(rng, side, max_offset=MAX_VIEW_OFFSET, scale=(0.75, 1.33), persp=0.0012,
                           max_rotation_deg=MAX_ROTATION_DEG):
    """H_region_from_view for a side x side view of a region of side + 2 * MARGIN pixels."""
    c = (side - 1) / 2.0
    theta = np.radians(rng.uniform(-max_rotation_deg, max_rotation_deg))
    s = np.exp(rng.uniform(np.log(scale[0]), np.log(scale[1])))
    rot = np.array([[np.cos(theta), -np.sin(theta), 0], [np.sin(theta), np.cos(theta), 0],
                    [0, 0, 1]]) @ np.diag([s, s, 1.0])
    proj = np.eye(3)
    proj[2, :2] = rng.uniform(-persp, persp, 2)
    t = rng.uniform(-max_offset, max_offset, 2) * side
    to_region = centred(c + MARGIN)
    to_region[:2, 2] += t
    return to_region @ rot @ proj @ np.linalg.inv(centred(c))


def photometric(rng, bgr, strength=1.0):
    """The simulator's image effects on a BGR uint8 image (strength 1: a frame; ~0.3: a map)."""
    img = bgr.astype(np.float32) / 255.0
    k = strength
    img *= np.exp(rng.normal(0, 0.08 * k, 3)).astype(np.float32)  # white balance
    gray = img.mean(axis=2, keepdims=True)
    img = gray + (img - gray) * np.float32(np.exp(rng.normal(0, 0.3 * k)))  # saturation
    img = img * np.float32(np.exp(rng.normal(0, 0.25 * k)))  # exposure
    img = np.clip(img, 0, 1) ** np.float32(np.exp(rng.normal(0, 0.2 * k)))  # gamma
    h, w = img.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    if rng.random() < 0.35 * k:  # soft shadow: a blurred ellipse darkened
        cx, cy = rng.uniform(0, w), rng.uniform(0, h)
        ax, ay = rng.uniform(0.1, 0.5) * w, rng.uniform(0.1, 0.5) * h
        m = (((xx - cx) / ax) ** 2 + ((yy - cy) / ay) ** 2 < 1).astype(np.float32)
        m = cv2.GaussianBlur(m, (0, 0), rng.uniform(3, 12))
        img *= (1 - rng.uniform(0.2, 0.5) * m)[..., None]
    if rng.random() < 0.3 * k:  # vignetting
        r2 = ((xx - w / 2) ** 2 + (yy - h / 2) ** 2) / (0.5 * (w * w + h * h) / 2)
        img *= (1 - rng.uniform(0.1, 0.35) * r2)[..., None]
    if rng.random() < 0.25 * k:  # haze
        a = rng.uniform(0.05, 0.25)
        img = img * (1 - a) + a * np.float32(rng.uniform(0.6, 0.9))
    u = rng.random()
    if u < 0.45 * k:  # defocus
        img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.4, 1.3))
    elif u < 0.6 * k:  # motion blur
        n = int(rng.integers(3, 8))
        ker = np.zeros((n, n), np.float32)
        ker[n // 2] = 1.0 / n
        ker = cv2.warpAffine(ker, cv2.getRotationMatrix2D(((n - 1) / 2, (n - 1) / 2),
                                                          rng.uniform(0, 180), 1.0), (n, n))
        img = cv2.filter2D(img, -1, ker / max(ker.sum(), 1e-6))
    img = img + rng.normal(0, rng.uniform(0, 0.025 * k), img.shape).astype(np.float32)  # noise
    out = np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8)
    if rng.random() < 0.7 * k:  # JPEG
        q = int(rng.integers(40, 96))
        out = cv2.imdecode(cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, q])[1], 1)
    return out


def coarser_map(rng, bgr):
    """A worse map: down-sampled by 1.3-2.5 and back up."""
    f = rng.uniform(1.3, 2.5)
    h, w = bgr.shape[:2]
    small = cv2.resize(bgr, (max(8, int(w / f)), max(8, int(h / f))), interpolation=cv2.INTER_AREA)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)


def shi_tomasi(gray, n=400):
    pts = cv2.goodFeaturesToTrack(gray, n, 0.01, 3, blockSize=3)
    return np.zeros((0, 2), np.float32) if pts is None else pts.reshape(-1, 2)


def corner_labels(patch_gray, view_clean_gray, H_view_from_patch, view_valid, tol=2.0):
    """Keypoint labels for patch and view: Shi-Tomasi corners of the patch that are repeatable.

    A corner of the patch is kept when, warped by the known homography, it lands inside the valid
    view within `tol` px of a Shi-Tomasi corner of the clean (photometrically untouched) view.
    Both images are then labelled with the same ground points, so the labels are consistent
    under the warp (what homographic adaptation buys SuperPoint, without a base network).
    Returns two (P/8 x P/8) uint8 maps of cell labels: 0..63 = row-major position in the cell,
    64 = dustbin (no keypoint in the cell).
    """
    side = patch_gray.shape[0]
    pp = shi_tomasi(patch_gray)
    pv = shi_tomasi(view_clean_gray)
    lab_p = np.full((side // CELL, side // CELL), 64, np.uint8)
    lab_v = lab_p.copy()
    if len(pp) == 0 or len(pv) == 0:
        return lab_p, lab_v, 0
    w = cv2.perspectiveTransform(pp.reshape(-1, 1, 2).astype(np.float64),
                                 H_view_from_patch).reshape(-1, 2)
    d = np.sqrt(((w[:, None, :] - pv[None, :, :]) ** 2).sum(-1)).min(1)
    inside = (w[:, 0] >= 0) & (w[:, 1] >= 0) & (w[:, 0] <= side - 1) & (w[:, 1] <= side - 1)
    n = 0
    for (x, y), (u, v), ok, dist in zip(pp, w, inside, d):  # strongest first
        if not ok or dist > tol:
            continue
        xi, yi, ui, vi = int(round(x)), int(round(y)), int(round(u)), int(round(v))
        xi, yi = min(xi, side - 1), min(yi, side - 1)
        ui, vi = min(ui, side - 1), min(vi, side - 1)
        if not view_valid[vi, ui]:
            continue
        cp, cv_ = (yi // CELL, xi // CELL), (vi // CELL, ui // CELL)
        if lab_p[cp] != 64 or lab_v[cv_] != 64:
            continue
        lab_p[cp] = (yi % CELL) * CELL + xi % CELL
        lab_v[cv_] = (vi % CELL) * CELL + ui % CELL
        n += 1
    return lab_p, lab_v, n


def map_look(rng, bgr):
    """How a map patch is shown in training: half of them coarser, a light colour change."""
    if rng.random() < 0.5:
        bgr = coarser_map(rng, bgr)
    return photometric(rng, bgr, 0.3)


def neighbour_patch(rng, m, cx, cy, side, mpp, tries=8):
    """A hard negative for the triplet loss: the map patch of the same size 0.6-1.0 patch sides
    away from (cx, cy) in a random direction (a next or next-but-one patch of glvl's index, which
    overlaps by half: the same kind of ground, often part of the view, but mostly not the view's
    centre; the loss drops it when it holds the centre), fully on valid map; after `tries`
    failed directions, anywhere on the map. Returns (BGR patch, centre px)."""
    w = side * mpp / m.resolution
    for i in range(tries + 50):
        if i < tries:
            angle, dist = rng.uniform(0, 2 * np.pi), rng.uniform(0.6, 1.0) * w
            nx, ny = cx + dist * np.cos(angle), cy + dist * np.sin(angle)
        else:
            nx, ny = rng.uniform(w / 2, m.width - w / 2), rng.uniform(w / 2, m.height - w / 2)
        if not (w / 2 <= nx <= m.width - w / 2 and w / 2 <= ny <= m.height - w / 2):
            continue
        img, mask = read_region(m, nx, ny, side, mpp)
        if (mask > 0).all():
            return map_look(rng, img), (nx, ny)
    raise RuntimeError("no valid neighbour patch")


def make_sample(rng, maps, map_weights, max_offset=MAX_VIEW_OFFSET):
    side, region = PATCH, PATCH + 2 * MARGIN
    while True:
        mi = int(rng.choice(len(maps), p=map_weights))
        m = maps[mi]
        lo, hi = (0.25, 0.8) if mi == 0 else (0.35, 0.5)
        mpp = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        half = side * mpp / m.resolution / 2
        if m.width <= 2 * half or m.height <= 2 * half:
            continue
        cx, cy = rng.uniform(half, m.width - half), rng.uniform(half, m.height - half)
        img, mask = read_region(m, cx, cy, region, mpp)
        if (mask[MARGIN:MARGIN + side, MARGIN:MARGIN + side] == 0).any():
            continue  # the patch itself must lie fully on valid map
        H_region_from_view = random_view_homography(rng, side, max_offset)
        flags = cv2.WARP_INVERSE_MAP
        view = cv2.warpPerspective(img, H_region_from_view, (side, side), flags=cv2.INTER_LINEAR | flags)
        vvalid = cv2.warpPerspective(mask, H_region_from_view, (side, side),
                                     flags=cv2.INTER_NEAREST | flags, borderValue=0) > 0
        if vvalid.mean() < 0.85:
            continue
        H = np.linalg.inv(H_region_from_view) @ np.array([[1, 0, MARGIN], [0, 1, MARGIN], [0, 0, 1.0]])
        # The view's centre on the map: the region is read centred on (cx, cy).
        vc = H_region_from_view @ np.array([(side - 1) / 2.0, (side - 1) / 2.0, 1.0])
        scale = mpp / m.resolution
        vx = cx + (vc[0] / vc[2] - (region - 1) / 2.0) * scale
        vy = cy + (vc[1] / vc[2] - (region - 1) / 2.0) * scale
        patch = map_look(rng, img[MARGIN:MARGIN + side, MARGIN:MARGIN + side])
        nbr, nbr_centre = neighbour_patch(rng, m, cx, cy, side, mpp)
        view_clean = cv2.cvtColor(view, cv2.COLOR_BGR2GRAY)
        view = photometric(rng, view, 1.0)
        view[~vvalid] = 0
        pg = cv2.cvtColor(patch, cv2.COLOR_BGR2GRAY)
        vg = cv2.cvtColor(view, cv2.COLOR_BGR2GRAY)
        lab_p, lab_v, _ = corner_labels(pg, view_clean, H, vvalid)
        size_m = side * mpp
        return dict(patch=pg, view=vg, vvalid=vvalid.astype(np.uint8), H=H.astype(np.float32),
                    lab_p=lab_p, lab_v=lab_v,
                    meta=np.array([mi, cx * m.resolution, cy * m.resolution, size_m], np.float32),
                    meta_view=np.array([mi, vx * m.resolution, vy * m.resolution, size_m],
                                       np.float32),
                    nbr=cv2.cvtColor(nbr, cv2.COLOR_BGR2GRAY),
                    meta_nbr=np.array([mi, nbr_centre[0] * m.resolution,
                                       nbr_centre[1] * m.resolution, size_m], np.float32))


def generate(cache_dir, n, seed, log=print, data_dir=DEFAULT_DATA):
    """Generates n samples once (deterministic from seed) into
    cache_dir/pairs_<n>_<seed>_rot<MAX_ROTATION_DEG>_off<MAX_VIEW_OFFSET>_nbr.npz."""
    path = os.path.join(cache_dir, f"pairs_{n}_{seed}_rot{MAX_ROTATION_DEG:g}"
                                   f"_off{MAX_VIEW_OFFSET:g}_nbr.npz")
    if os.path.exists(path):
        return path
    maps = open_maps(cache_dir, data_dir=data_dir)
    area = np.array([m.width * m.height * m.resolution ** 2 for m in maps])
    weights = np.array([0.88, 0.12]) if len(maps) == 2 else np.ones(1)
    log(f"data: maps {[m.path for m in maps]} areas {np.round(area).tolist()} m2, weights {weights}")
    rng = np.random.default_rng(seed)
    keys = ["patch", "view", "vvalid", "H", "lab_p", "lab_v", "meta", "meta_view", "nbr",
            "meta_nbr"]
    out = {k: [] for k in keys}
    for i in range(n):
        s = make_sample(rng, maps, weights)
        for k in keys:
            out[k].append(s[k])
        if (i + 1) % 500 == 0:
            log(f"data: {i + 1}/{n} samples")
    tmp = path + ".tmp.npz"
    np.savez(tmp, **{k: np.stack(v) for k, v in out.items()})
    os.replace(tmp, path)
    return path


def load(path):
    d = np.load(path)
    return {k: d[k] for k in d.files}
