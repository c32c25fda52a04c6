"""Trains the GLVL encoder, joint and non-joint, and exports both to ONNX with C++ reference outputs.

    make train [TRAIN_ARGS="--quick"]
    PYTHONPATH=build/bindings/python build/train-venv/bin/python plugins/dnn/training/train.py

joint     one encoder; epochs alternate retrieval (triplet) / local (keypoint CE + descriptor hinge)
          objectives, each with its own Adam; the shared encoder gets both.
separate  the non-joint baseline: the same architecture with two encoders (one per objective, both
          from ImageNet), trained on the same alternating schedule with the same data, steps and
          optimisers, so the only difference from `joint` is that no weight is shared.

Writes build/train/<model>.pt, build/train/losses.csv, build/train/train.log,
plugins/dnn/models/<model>.{onnx,yaml}, tests/dnn/data/<model>_reference.yml.gz.
"""

import argparse
import csv
import json
import os
import sys
import time

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import data  # noqa: E402
import losses  # noqa: E402
from export import export  # noqa: E402
from model import build_model, count_parameters  # noqa: E402

ROOT = data.ROOT
MODELS_DIR = os.path.join(ROOT, "plugins", "dnn", "models")
TEST_DATA = os.path.join(ROOT, "tests", "dnn", "data")


class Log:
    def __init__(self, path):
        self.f = open(path, "a")

    def __call__(self, msg):
        line = f"[{time.strftime('%H:%M:%S')}] {msg}"
        print(line, flush=True)
        self.f.write(line + "\n")
        self.f.flush()


def tensors(d, ids):
    f = lambda k: torch.from_numpy(d[k][ids])  # noqa: E731
    return dict(patch=f("patch").float().unsqueeze(1) / 255.0,
                view=f("view").float().unsqueeze(1) / 255.0,
                vvalid=f("vvalid"), H=f("H").float(), lab_p=f("lab_p").long(),
                lab_v=f("lab_v").long(), meta=f("meta").float(),
                meta_view=f("meta_view").float(),
                nbr=f("nbr").float().unsqueeze(1) / 255.0, meta_nbr=f("meta_nbr").float())


def local_losses(net, b):
    n = b["patch"].shape[0]
    semi, desc = net.forward_local(torch.cat([b["patch"], b["view"]]))
    vcells = losses.cell_valid(b["vvalid"])
    kp = 0.5 * (losses.keypoint_loss(semi[:n], b["lab_p"])
                + losses.keypoint_loss(semi[n:], b["lab_v"], vcells))
    ds, dpos, dneg = losses.descriptor_loss(desc[:n], desc[n:], b["H"], vcells)
    return kp + ds, dict(kp=kp.item(), desc=ds.item(), desc_pos=dpos.item(), desc_neg=dneg.item())


def retrieval_losses(net, b):
    n = b["patch"].shape[0]
    g = net.forward_global(torch.cat([b["patch"], b["view"], b["nbr"]]))
    loss, acc = losses.triplet_loss(g[:n], g[n:2 * n], b["meta"], b["meta_view"],
                                    g_nbr=g[2 * n:], meta_nbr=b["meta_nbr"])
    return loss, dict(triplet=loss.item(), batch_acc=acc.item(), gem_p=net.gem.p.item())


def evaluate_losses(net, d, ids, bs):
    net.eval()
    sums, n = {}, 0
    with torch.no_grad():
        for i in range(0, len(ids) - bs + 1, bs):
            b = tensors(d, ids[i:i + bs])
            _, a = local_losses(net, b)
            _, r = retrieval_losses(net, b)
            for k, v in {**a, **r}.items():
                sums[k] = sums.get(k, 0.0) + v
            n += 1
    net.train()
    return {k: v / max(n, 1) for k, v in sums.items()}


def train_model(name, separate, d, train_ids, val_ids, args, log, writer):
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    net = build_model(args.descriptor_dim, 256, separate=separate).train()
    log(f"{name}: {count_parameters(net)} parameters, separate={separate}")
    opts = {"retrieval": torch.optim.Adam(net.retrieval_parameters(), lr=args.lr),
            "local": torch.optim.Adam(net.local_parameters(), lr=args.lr)}
    per_objective = (args.epochs + 1) // 2
    done = {"retrieval": 0, "local": 0}
    stream = np.zeros(0, int)  # the training pairs in a running random order
    val = {}
    t_start = time.time()
    for epoch in range(args.epochs):
        objective = "retrieval" if epoch % 2 == 0 else "local"
        opt = opts[objective]
        # cosine decay over this objective's own epochs
        lr = args.lr * (0.1 + 0.9 * 0.5 * (1 + np.cos(np.pi * done[objective] / per_objective)))
        for g in opt.param_groups:
            g["lr"] = lr
        bs = args.batch_retrieval if objective == "retrieval" else args.batch_local
        sums, steps, t0 = {}, 0, time.time()
        for _ in range(max(1, args.pairs_per_epoch // bs)):
            if len(stream) < bs:
                stream = np.concatenate([stream, rng.permutation(train_ids)])
            b = tensors(d, stream[:bs])
            stream = stream[bs:]
            fn = retrieval_losses if objective == "retrieval" else local_losses
            loss, parts = fn(net, b)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            for k, v in parts.items():
                sums[k] = sums.get(k, 0.0) + v
            steps += 1
            if steps % 20 == 0:
                log(f"{name} epoch {epoch} {objective} step {steps}: "
                    + " ".join(f"{k} {v / steps:.4f}" for k, v in sums.items())
                    + f" ({(time.time() - t0) / steps:.2f} s/step)")
        done[objective] += 1
        train = {k: v / max(steps, 1) for k, v in sums.items()}
        val = evaluate_losses(net, d, val_ids, args.batch_local)
        row = dict(model=name, epoch=epoch, objective=objective, lr=round(lr, 6), steps=steps,
                   seconds=round(time.time() - t0, 1),
                   train_loss=round(train.get("triplet", train.get("kp", 0) + train.get("desc", 0)), 5),
                   **{f"val_{k}": round(v, 5) for k, v in val.items()})
        writer.writerow(row)
        log(f"{name} epoch {epoch} {objective} done in {row['seconds']} s: train "
            + json.dumps({k: round(v, 4) for k, v in train.items()}) + " val "
            + json.dumps({k: round(v, 4) for k, v in val.items()}))
    before = val
    recalibrate_bn(net, d, train_ids, args.batch_local)
    val = evaluate_losses(net, d, val_ids, args.batch_local)
    log(f"{name}: batch-norm statistics recalibrated; val before "
        + json.dumps({k: round(v, 4) for k, v in before.items()}) + " after "
        + json.dumps({k: round(v, 4) for k, v in val.items()}))
    net.eval()
    return net, time.time() - t_start, val


def recalibrate_bn(net, d, ids, bs, batches=24):
    """Exact batch-norm statistics for the final weights (cumulative average over fixed batches).

    Lite0's BN momentum 0.01 lets the running statistics lag the weights by ~100 steps, and the
    heads' statistics only move in local epochs; the exported graph uses the running values.
    """
    bns = [m for m in net.modules() if isinstance(m, torch.nn.BatchNorm2d)]
    for m in bns:
        m.reset_running_stats()
        m.momentum = None
    net.train()
    with torch.no_grad():
        for i in range(min(batches, len(ids) // bs)):
            b = tensors(d, ids[i * bs:(i + 1) * bs])
            x = torch.cat([b["patch"], b["view"]])
            net.forward_local(x)
            net.forward_global_map(x)
    for m in bns:
        m.momentum = 0.01
    net.eval()


def parse_args():
    """The command line; --quick and the output folders resolved."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="tiny data and 2 epochs: a smoke test")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--samples", type=int, default=2400, help="pairs generated into the cache")
    ap.add_argument("--val", type=int, default=64, help="of which held out for validation losses")
    ap.add_argument("--epochs", type=int, default=12, help="alternating: even retrieval, odd local")
    ap.add_argument("--pairs-per-epoch", type=int, default=1536)
    ap.add_argument("--batch-local", type=int, default=16)
    ap.add_argument("--batch-retrieval", type=int, default=24)
    ap.add_argument("--lr", type=float, default=5e-4)
    ap.add_argument("--descriptor-dim", type=int, default=64)
    ap.add_argument("--threads", type=int, default=2, help="torch threads per model process")
    ap.add_argument("--jobs", type=int, default=2,
                    help="train the models in this many parallel processes (each seeded alone, "
                         "so the result does not depend on it); on a busy 2-core machine two "
                         "1-thread processes beat one 2-thread process")
    ap.add_argument("--models", default="joint,separate")
    ap.add_argument("--export-only", action="store_true",
                    help="no training: load build/train/<model>.pt, recalibrate batch norm, export")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "train"))
    ap.add_argument("--cache", default=os.path.join(ROOT, "build", "train_cache"))
    ap.add_argument("--data", default=data.DEFAULT_DATA,
                    help="the shared data folder with turku/tiles (default $GLVL_DATA, else "
                         "../shared/data beside the repository)")
    ap.add_argument("--models-dir", default="",
                    help=f"where the ONNX + sidecars go (default {MODELS_DIR}; with --quick <out>/models)")
    ap.add_argument("--references-dir", default="",
                    help=f"where the C++ reference files go (default {TEST_DATA}; with --quick <out>/references)")
    args = ap.parse_args()
    if args.quick and args.out == ap.get_default("out"):
        args.out = os.path.join(ROOT, "build", "train_quick")  # never overwrite the real run
    args.models_dir = args.models_dir or (os.path.join(args.out, "models") if args.quick else MODELS_DIR)
    args.references_dir = args.references_dir or (
        os.path.join(args.out, "references") if args.quick else TEST_DATA)
    if args.quick:
        args.samples, args.val, args.epochs, args.pairs_per_epoch = 96, 32, 2, 64
    return args


def train_and_export(model, d, train_ids, val_ids, args, log, writer):
    """Trains `model` ("joint" or "separate"; with --export-only loads it), saves and exports it;
    its summary."""
    name = f"glvl_{model}"
    if args.export_only:
        net = build_model(args.descriptor_dim, 256, separate=model == "separate")
        net.load_state_dict(torch.load(os.path.join(args.out, f"{name}.pt")))
        before = evaluate_losses(net, d, val_ids, args.batch_local)
        recalibrate_bn(net, d, train_ids, args.batch_local)
        val, seconds = evaluate_losses(net, d, val_ids, args.batch_local), 0.0
        net.eval()
        log(f"{name}: loaded, batch norm recalibrated; val before "
            + json.dumps({k: round(v, 4) for k, v in before.items()}) + " after "
            + json.dumps({k: round(v, 4) for k, v in val.items()}))
    else:
        net, seconds, val = train_model(name, model == "separate", d, train_ids, val_ids,
                                        args, log, writer)
    torch.save(net.state_dict(), os.path.join(args.out, f"{name}.pt"))
    info = export(net, name, args.models_dir, args.references_dir, log)
    log(f"{name}: trained in {seconds / 60:.1f} min")
    return dict(train_seconds=round(seconds), final_val=val, **info,
                parameters=count_parameters(net))


def main():
    args = parse_args()
    models = args.models.split(",")
    if args.jobs > 1 and len(models) > 1 and not args.export_only:
        return run_parallel(args, models)
    torch.set_num_threads(args.threads)
    cv2.setNumThreads(args.threads)
    os.makedirs(args.out, exist_ok=True)
    log = Log(os.path.join(args.out, "train.log"))
    log(f"train.py {json.dumps(vars(args))}")
    t0 = time.time()
    cache = data.generate(args.cache, args.samples, args.seed, log, args.data)
    d = data.load(cache)
    log(f"data: {cache} ({len(d['patch'])} pairs, {time.time() - t0:.0f} s, "
        f"{(d['lab_p'] != 64).sum((1, 2)).mean():.0f} labelled keypoints per patch)")
    ids = np.arange(len(d["patch"]))
    val_ids, train_ids = ids[:args.val], ids[args.val:]
    suffix = ("" if len(models) > 1 else "_" + models[0]) + ("_export" if args.export_only else "")
    csv_path = os.path.join(args.out, f"losses{suffix}.csv")
    fields = ["model", "epoch", "objective", "lr", "steps", "seconds", "train_loss", "val_kp",
              "val_desc", "val_desc_pos", "val_desc_neg", "val_triplet", "val_batch_acc", "val_gem_p"]
    summary = {}
    with open(csv_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for model in models:
            summary[f"glvl_{model}"] = train_and_export(model, d, train_ids, val_ids, args, log,
                                                        writer)
            f.flush()
    with open(os.path.join(args.out, f"summary{suffix}.json"), "w") as f:
        json.dump(dict(args=vars(args), models=summary), f, indent=1)
    log(f"all done in {(time.time() - t0) / 60:.1f} min")


def run_parallel(args, models):
    """One process per model (after generating the shared cache once), then merged outputs."""
    import subprocess
    os.makedirs(args.out, exist_ok=True)
    log = Log(os.path.join(args.out, "train.log"))
    t0 = time.time()
    data.generate(args.cache, args.samples, args.seed, log, args.data)  # once, before they share it
    threads = max(1, args.threads // args.jobs)
    procs = [subprocess.Popen([sys.executable, os.path.abspath(__file__)] + sys.argv[1:]
                              + ["--models", m, "--jobs", "1", "--threads", str(threads)])
             for m in models]
    codes = [p.wait() for p in procs]
    if any(codes):
        raise SystemExit(f"training processes failed: {dict(zip(models, codes))}")
    rows, summary = [], {}
    for m in models:
        with open(os.path.join(args.out, f"losses_{m}.csv")) as f:
            r = list(csv.reader(f))
            rows += r if not rows else r[1:]
        with open(os.path.join(args.out, f"summary_{m}.json")) as f:
            s = json.load(f)
            summary.update(s["models"])
    with open(os.path.join(args.out, "losses.csv"), "w", newline="") as f:
        csv.writer(f).writerows(rows)
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(dict(args=vars(args), models=summary), f, indent=1)
    log(f"all done in {(time.time() - t0) / 60:.1f} min ({len(models)} parallel processes)")


if __name__ == "__main__":
    main()
