#!/usr/bin/env python3
"""How steady this machine's cores are: one fixed busy loop per core, its speed every quarter of a
second as a share of its own median. A shared host shows phases where a core runs at a fraction of
its speed; a paced run's capacity moves with them. Usage: python3 bench/core-speed.py [SECONDS]"""
import multiprocessing
import os
import sys
import time


def probe(seconds, out):
    start = t = time.monotonic()
    speeds = []
    while t - start < seconds:
        n, t0 = 0, time.monotonic()
        while True:
            for _ in range(1000):
                pass
            n += 1
            t = time.monotonic()
            if t - t0 >= 0.25:
                break
        speeds.append(n / (t - t0))
    out.put(speeds)


if __name__ == "__main__":
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 60
    out = multiprocessing.Queue()
    workers = [multiprocessing.Process(target=probe, args=(seconds, out)) for _ in range(os.cpu_count() or 1)]
    for w in workers:
        w.start()
    results = [out.get() for _ in workers]
    for w in workers:
        w.join()
    for k, speeds in enumerate(results):
        median = sorted(speeds)[len(speeds) // 2]
        share = [s / median for s in speeds]
        slow = sum(s < 0.8 for s in share)
        print(f"loop {k}: {len(share)} quarter-seconds; slowest {min(share):.2f} of its median; "
              f"below 0.8 for {slow / 4:.1f} s; fastest {max(share):.2f}")
