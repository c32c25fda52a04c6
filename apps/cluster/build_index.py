#!/usr/bin/python3
"""Build a glvl patch index in shards on a Dask cluster, then merge them.

Each shard is `glvl-localize index ... --shard I/N`, run as a process on a Dask worker (Dask
schedules and reports; glvl detects), and the merge `glvl-localize index ... --merge N` runs
here once every shard is written. A shard that fails fails the build with glvl's message. The
workers must see the map, the config and the index's folder at the same paths as this machine
(a shared file system), and have glvl-localize.

Examples:
  # 4 shards on a local cluster of 2 single-threaded workers
  apps/cluster/build_index.py --shards 4 --local-workers 2 -- \\
      --map region.tif --preset sift --index region.idx
  # on a running cluster (dask scheduler / dask worker on each machine)
  apps/cluster/build_index.py --shards 64 --scheduler tcp://head:8786 -- \\
      --map /shared/region.tif --preset sift --index /shared/region.idx
"""

import argparse
import os
import shutil
import subprocess
import sys
import time


def run_shard(glvl, index_args, shard, count, threads):
    """Builds one shard on a worker; returns (shard, seconds). Raises with glvl's message."""
    start = time.monotonic()
    command = [glvl, "index", *index_args, "--shard", f"{shard}/{count}"]
    if threads > 0:
        command += ["--threads", str(threads)]
    done = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines()
        raise RuntimeError(f"shard {shard}/{count} failed ({done.returncode}): "
                           f"{lines[-1] if lines else 'no message'}")
    return shard, time.monotonic() - start


def index_path(index_args):
    """The --index value among glvl-localize index's options (--index PATH or --index=PATH)."""
    for k, arg in enumerate(index_args):
        if arg == "--index" and k + 1 < len(index_args):
            return index_args[k + 1]
        if arg.startswith("--index="):
            return arg[len("--index="):]
    return None


def default_glvl():
    here = os.path.dirname(os.path.abspath(__file__))
    built = os.path.join(here, "..", "..", "build", "apps", "localize", "glvl-localize")
    return os.path.normpath(built) if os.path.exists(built) else shutil.which("glvl-localize")


def main(argv=None):
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--shards", type=int, required=True, help="number of shards, N >= 1")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://...)")
    where.add_argument("--local-workers", type=int,
                       help="start a local Dask cluster of this many single-threaded workers")
    parser.add_argument("--threads", type=int, default=1,
                        help="threads per shard for OpenCV (default 1; 0: every core)")
    parser.add_argument("--keep-shards", action="store_true",
                        help="keep the shard files after the merge (default: removed)")
    parser.add_argument("--glvl", default=default_glvl(),
                        help="the glvl-localize executable (default: this checkout's build, "
                             "else PATH)")
    parser.add_argument("index_args", nargs=argparse.REMAINDER,
                        help="after --: glvl-localize index's options (--map, --preset or "
                             "--config, --index)")
    args = parser.parse_args(argv)
    index_args = args.index_args[1:] if args.index_args[:1] == ["--"] else args.index_args
    if args.shards < 1:
        parser.error("--shards must be >= 1")
    if index_path(index_args) is None:
        parser.error("give glvl-localize index's options after --, with --index")
    if not args.glvl or not os.path.exists(args.glvl):
        parser.error("glvl-localize not found: build it (make build) or give --glvl")
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        sys.exit("build_index.py: needs Dask's distributed scheduler "
                 "(Debian: python3-distributed; PyPI: dask[distributed])")

    start = time.monotonic()
    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=args.local_workers, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        futures = [client.submit(run_shard, args.glvl, index_args, shard, args.shards,
                                 args.threads, pure=False, key=f"glvl-shard-{shard}")
                   for shard in range(args.shards)]
        for done, future in enumerate(as_completed(futures), 1):
            shard, seconds = future.result()
            print(f"build_index.py: shard {shard} of {args.shards} built in {seconds:.1f} s "
                  f"({done}/{args.shards})", file=sys.stderr)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    merge = [args.glvl, "index", *index_args, "--merge", str(args.shards)]
    merged = subprocess.run(merge + (["--keep-shards"] if args.keep_shards else []))
    if merged.returncode != 0:
        return merged.returncode
    print(f"build_index.py: {args.shards} shards built and merged in "
          f"{time.monotonic() - start:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
