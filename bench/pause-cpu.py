#!/usr/bin/env python3
"""Pauses the way this machine's host now and then pauses its guest (one CPU taken away for about
100 ms, docs/speed.md), on demand, so that a paced run's answer to a pause can be measured rather
than waited for.

  --pid PID   stops one thread of process PID (picked at random among those that used CPU in the
              second before) for the pause, as a CPU the host freezes stops the thread on it: the
              thread keeps whatever it holds, and nothing can move it elsewhere. (ptrace; root.)
  --cpu N     runs a real-time (SCHED_FIFO) spin on CPU N for the pause instead. Milder: the kernel
              can move the thread it preempts to another CPU.

Usage: python3 bench/pause-cpu.py (--pid PID | --cpu N) [--pause-ms MS] [--every-s S] [--count K]
       [--start-s S]
Prints one line per pause: its start (seconds since this started), its length and what it paused."""
import argparse
import ctypes
import os
import random
import sys
import time

parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
target = parser.add_mutually_exclusive_group(required=True)
target.add_argument("--pid", type=int, help="stop one busy thread of this process")
target.add_argument("--cpu", type=int, help="take this CPU with a real-time spin")
parser.add_argument("--pause-ms", type=float, default=100, help="length of each pause (default 100)")
parser.add_argument("--every-s", type=float, default=10, help="seconds from one pause to the next (default 10)")
parser.add_argument("--count", type=int, default=10, help="how many pauses (default 10)")
parser.add_argument("--start-s", type=float, default=5, help="seconds before the first (default 5)")
args = parser.parse_args()

libc = ctypes.CDLL(None, use_errno=True)
libc.ptrace.argtypes = [ctypes.c_long, ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p]
PTRACE_DETACH, PTRACE_SEIZE, PTRACE_INTERRUPT, WALL = 17, 0x4206, 0x4207, 0x40000000


def cpu_ticks(pid):
    """Each thread's user + system ticks."""
    ticks = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            ticks[int(tid)] = int(fields[11]) + int(fields[12])
        except (FileNotFoundError, ProcessLookupError):
            pass
    return ticks


def stop_a_thread(pid, seconds, before):
    now = cpu_ticks(pid)
    busy = [tid for tid, t in now.items() if t > before.get(tid, t)] or list(now)
    tid = random.choice(busy)
    if libc.ptrace(PTRACE_SEIZE, tid, None, None) != 0 or libc.ptrace(PTRACE_INTERRUPT, tid, None, None) != 0:
        sys.exit(f"pause-cpu.py: ptrace of thread {tid}: {os.strerror(ctypes.get_errno())} (root is needed)")
    os.waitpid(tid, WALL)
    time.sleep(seconds)
    libc.ptrace(PTRACE_DETACH, tid, None, None)
    with open(f"/proc/{pid}/task/{tid}/comm") as f:
        name = f.read().strip()
    return f"thread {tid} ({name}) of {len(busy)} busy"


def take_the_cpu(seconds):
    began = time.monotonic()
    while time.monotonic() - began < seconds:
        pass
    return f"CPU {args.cpu}"


if args.cpu is not None:
    os.sched_setaffinity(0, {args.cpu})
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(50))
    except PermissionError:
        sys.exit("pause-cpu.py: a real-time thread needs root (or CAP_SYS_NICE)")

start = time.monotonic()
for k in range(args.count):
    due = start + args.start_s + k * args.every_s
    before = cpu_ticks(args.pid) if args.pid is not None else {}
    # Sleeping lets everything else run until the pause is due; the ticks are those of the second before it.
    while (left := due - time.monotonic()) > 1:
        time.sleep(left - 1)
        before = cpu_ticks(args.pid) if args.pid is not None else {}
    while (left := due - time.monotonic()) > 0:
        time.sleep(left)
    began = time.monotonic()
    what = stop_a_thread(args.pid, args.pause_ms / 1e3, before) if args.pid is not None else take_the_cpu(args.pause_ms / 1e3)
    print(f"pause {k + 1}: {began - start:.3f} s, {(time.monotonic() - began) * 1e3:.1f} ms, {what}", flush=True)
