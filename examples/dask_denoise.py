#!/usr/bin/env python3
"""Denoises every recording of a folder across a Dask cluster: one task per recording.

    examples/dask_denoise.py IN_DIR OUT_DIR [--scheduler ADDRESS] [--workers N]
                             [--model FILE | --filter SPEC] [--threads T] [--geometry WxH]
                             [--no-cluster]

Each task reads one recording, decides every event with evdenoise (the shipped model unless
--model or --filter says otherwise) and writes the kept events to OUT_DIR under the same name
(as .aedat4 where evdenoise cannot write the input's format). A recording is one stream, decided
whole by one task, so the decisions are the ones a single-process run gives, event for event.

Without --scheduler a LocalCluster of N worker processes runs on this machine; with it, the
tasks go to that scheduler's workers (`dask scheduler` on one host, `dask worker ADDRESS` on
each of the others), which must see IN_DIR and OUT_DIR at the same paths (a shared file system)
and import evdenoise (PYTHONPATH=PREFIX/lib/python3/dist-packages). --no-cluster runs the same
tasks one after another in this process, for comparison.
"""

import argparse
import os
import sys
import time

import evdenoise

WRITABLE = {".txt", ".csv", ".aedat", ".aedat4", ".dat", ".h5", ".hdf5", ".mat"}


def output_name(name):
    stem, ext = os.path.splitext(name)
    return name if ext.lower() in WRITABLE else stem + ".aedat4"


def denoise_one(in_path, out_path, model, filter_spec, threads, geometry):
    """One recording, whole: returns what a summary line needs."""
    start = time.perf_counter()
    width, height = evdenoise.geometry(in_path, geometry=geometry)
    events = evdenoise.read(in_path, geometry=geometry)
    keep, _ = evdenoise.Denoiser(width, height, model=model, filter=filter_spec, threads=threads).decide(events)
    evdenoise.write(out_path, events[keep], geometry=(width, height))
    return {"file": os.path.basename(in_path), "in": len(events), "kept": int(keep.sum()),
            "seconds": time.perf_counter() - start, "host": os.uname().nodename}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("in_dir")
    parser.add_argument("out_dir")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    parser.add_argument("--model", help="model file (.safetensors; default: the shipped model)")
    parser.add_argument("--filter", dest="filter_spec", help="a classical filter instead of the model, e.g. stcf:k=3,dt=2000")
    parser.add_argument("--geometry", help="WxH for recordings whose files give none (text, headerless DAT)")
    parser.add_argument("--threads", type=int, default=1, help="threads per task (default 1: one task per core)")
    parser.add_argument("--no-cluster", action="store_true", help="run the tasks in this process, one after another")
    args = parser.parse_args()

    names = sorted(n for n in os.listdir(args.in_dir) if os.path.isfile(os.path.join(args.in_dir, n)) and not n.startswith("."))
    if not names:
        sys.exit(f"dask_denoise: no recordings in {args.in_dir}")
    os.makedirs(args.out_dir, exist_ok=True)
    jobs = [(os.path.join(args.in_dir, n), os.path.join(args.out_dir, output_name(n)), args.model, args.filter_spec, args.threads, args.geometry)
            for n in names]

    start = time.perf_counter()
    if args.no_cluster:
        results = [denoise_one(*job) for job in jobs]
    else:
        from dask.distributed import Client, LocalCluster, as_completed

        cluster = None if args.scheduler else LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                                           dashboard_address=None)
        with Client(args.scheduler or cluster) as client:
            print(f"dask_denoise: {len(jobs)} recordings on {len(client.scheduler_info()['workers'])} workers", file=sys.stderr)
            futures = [client.submit(denoise_one, *job, pure=False) for job in jobs]
            results = []
            for done, future in enumerate(as_completed(futures), 1):
                r = future.result()  # a task's error (a bad file) stops the run with its message
                results.append(r)
                print(f"[{done}/{len(jobs)}] {r['file']}: {r['kept']} of {r['in']} kept ({r['seconds']:.1f} s on {r['host']})", file=sys.stderr)
        if cluster is not None:
            cluster.close()

    total_in = sum(r["in"] for r in results)
    total_kept = sum(r["kept"] for r in results)
    print(f"{len(results)} recordings, {total_in} events in, {total_kept} kept, {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
