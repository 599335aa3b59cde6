#!/usr/bin/env python3
"""How late this machine wakes a thread that sleeps 1 ms at a time: stalls that no pipeline
causes, for reading a paced run's latency tail. Usage: python3 bench/wakeup-gaps.py [SECONDS]"""
import sys
import time

seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 120
start = last = time.monotonic()
late = []
wakeups = 0
while last - start < seconds:
    time.sleep(0.001)
    now = time.monotonic()
    late.append(now - last)
    last = now
    wakeups += 1
print(f"{wakeups} wakeups in {seconds:.0f} s; largest gap {max(late) * 1e3:.1f} ms; "
      f"gaps over 5 ms: {sum(g > 0.005 for g in late)}, over 15 ms: {sum(g > 0.015 for g in late)}, "
      f"over 30 ms: {sum(g > 0.03 for g in late)}")
