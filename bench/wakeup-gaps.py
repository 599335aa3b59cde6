#!/usr/bin/env python3
"""How late this machine runs a thread that sleeps 1 ms at a time (or, with --spin, one that
never sleeps and only reads the clock): stalls that no pipeline causes, for reading a paced run's
latency tail. A sleeping thread's gaps include the wake-up; a spinning one's only the times the
machine took its core away. Usage: python3 bench/wakeup-gaps.py [SECONDS] [--spin]"""
import sys
import time

args = [a for a in sys.argv[1:] if a != "--spin"]
spin = "--spin" in sys.argv[1:]
seconds = float(args[0]) if args else 120
start = last = time.monotonic()
gaps = []
wakeups = 0
while last - start < seconds:
    if spin:
        # Gaps between clock reads that are far apart: the loop itself takes a microsecond.
        now = time.monotonic()
        if now - last > 0.001:
            gaps.append(now - last)
        last = now
        continue
    time.sleep(0.001)
    now = time.monotonic()
    gaps.append(now - last)
    last = now
    wakeups += 1
what = "spinning: gaps over 1 ms" if spin else f"{wakeups} wakeups"
print(f"{what} in {seconds:.0f} s: {len(gaps)}; largest gap {max(gaps, default=0) * 1e3:.1f} ms; "
      f"gaps over 5 ms: {sum(g > 0.005 for g in gaps)}, over 15 ms: {sum(g > 0.015 for g in gaps)}, "
      f"over 30 ms: {sum(g > 0.03 for g in gaps)}")
