"""``bench can``: N base drivers against N fake bases over the loopback CAN broker.

The layout is a fleet's: every driver runs in its own process (on a robot it is
its own node), with a command source in that process publishing wheel commands
at ``--cmd-rate`` like the local planner; each driver/base pair has its own
broker channel; the broker and the fake bases (the robots' firmware) run in
two more processes. Each driver process measures, over ``--duration`` seconds
after a warm-up:

* rate: 0x111 frames sent per second (target 200 Hz +- 1 %);
* jitter p99: 99th percentile of |period - 5 ms| (target <= 1 ms);
* latency p99: from ``set_wheel_command`` to the return of ``bus.send`` of the
  first frame carrying it (target <= 5 ms);
* CPU: CPU time of the driver's own two threads over wall time, in % of one
  core (target <= 5 %); the whole process (command source included) is printed too.

The fake-base process also counts the 0x111 that arrived: ``rx Hz`` within the
window, and ``rx+1s`` including what it read up to 1 s after the window (a
starved fake-base process lags; frames lost on the bus lower both). ``--rt-priority N`` gives each driver's 0x111 thread SCHED_FIFO priority N (the
production setting where the robot permits it); ``--no-phase-lock`` shows what
the plain 200 Hz grid does to latency. ``--load N`` adds N busy processes (the
local planners' solves on a full machine); each driver then also reports its
feedback faults (0x221 silent for ``feedback_timeout_s``: the base is stopped)
and the share of the window it spent out of RUNNING. ``--json FILE`` writes ``rate_hz``,
``jitter_p99_ms``, ``latency_p99_ms`` and ``cpu_per_driver`` (% of one core),
each a list with one value per driver.
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import queue
import resource
import statistics
import time
from typing import Dict, List

import numpy as np

HELP = "N drivers with N fake bases over the loopback broker: 0x111 rate, jitter, latency, CPU"

_WARMUP_S = 1.5


def register(parser: argparse.ArgumentParser) -> None:
    """Options of ``bench can``."""
    parser.add_argument("--robots", type=int, default=8, help="driver/base pairs (default 8)")
    parser.add_argument("--duration", type=float, default=10.0, help="measured seconds (default 10)")
    parser.add_argument("--cmd-rate", type=float, default=200.0, help="wheel commands per second (default 200)")
    parser.add_argument("--no-phase-lock", action="store_true", help="plain 200 Hz grid, for comparison")
    parser.add_argument("--rt-priority", type=int, default=0,
                        help="SCHED_FIFO priority of each driver's 0x111 thread (0 = normal scheduler)")
    parser.add_argument("--load", type=int, default=0, help="busy processes beside the fleet (default 0)")
    parser.add_argument("--json", metavar="FILE", help="write the per-driver figures as JSON")


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print its figures."""
    ctx = multiprocessing.get_context("spawn")
    channels = [f"robot_{i}" for i in range(args.robots)]
    results = ctx.Queue()
    window = ctx.Array("d", 2)  # [t_start, t_end] in time.time(), set once everyone is ready
    go = ctx.Event()
    broker_proc = ctx.Process(target=_broker_worker, args=(channels, results), daemon=True)
    broker_proc.start()
    port = results.get(timeout=60)
    procs = [ctx.Process(target=_bases_worker, args=(port, broker_proc.pid, channels, window, go, results))]
    procs += [ctx.Process(target=_driver_worker,
                          args=(port, ch, args.cmd_rate, not args.no_phase_lock, args.rt_priority, window, go,
                                results))
              for ch in channels]
    procs += [ctx.Process(target=_busy_worker, args=(go, window), daemon=True) for _ in range(args.load)]
    for proc in procs:
        proc.start()
    waited = len(procs) - args.load
    figures: Dict[str, dict] = {}
    try:
        for _ in range(waited):  # every process is set up (bus open, driver enabled) before the window
            results.get(timeout=120)
        window[0] = time.time() + _WARMUP_S
        window[1] = window[0] + args.duration
        go.set()
        for _ in range(waited):
            item = results.get(timeout=args.duration + _WARMUP_S + 60)
            figures[item.pop("who")] = item
    except queue.Empty:
        missing = sorted(set(channels + ["bases"]) - set(figures))
        print(f"bench can: no figures from {', '.join(missing)} (crashed or hung; see stderr)")
        return 1
    finally:
        go.set()
        for proc in procs:
            proc.join(10)
            if proc.is_alive():
                proc.terminate()
        broker_proc.terminate()
        broker_proc.join(5)
    _report(args, channels, figures)
    return 0


def _report(args: argparse.Namespace, channels: List[str], figures: Dict[str, dict]) -> None:
    bases = figures.pop("bases")
    rows = [figures[ch] for ch in channels]
    print(f"bench can: {args.robots} drivers x {args.duration:g} s, commands at {args.cmd_rate:g} Hz, "
          f"phase lock {'off' if args.no_phase_lock else 'on'}, "
          f"tx priority {'SCHED_FIFO %d' % args.rt_priority if args.rt_priority else 'normal'}, "
          f"one process per driver, {args.load} busy processes beside")
    print(f"{'channel':10} {'rate Hz':>8} {'rx Hz':>8} {'rx+1s':>8} {'jit p50':>8} {'jit p99':>8} {'lat p50':>8} "
          f"{'lat p99':>8} {'cpu %':>6} {'proc %':>7} {'faults':>6} {'halt %':>6}")
    for ch, row in zip(channels, rows):
        print(f"{ch:10} {row['rate_hz']:8.2f} {bases['rx_hz'][ch]:8.2f} {bases['rx_late_hz'][ch]:8.2f} "
              f"{row['jitter_p50_ms']:8.3f} "
              f"{row['jitter_p99_ms']:8.3f} {row['latency_p50_ms']:8.3f} {row['latency_p99_ms']:8.3f} "
              f"{row['cpu_pct']:6.2f} {row['process_cpu_pct']:7.2f} {row['feedback_faults']:6d} "
              f"{row['halted_pct']:6.1f}")
    med = {key: statistics.median(r[key] for r in rows) for key in rows[0]}
    print(f"{'median':10} {med['rate_hz']:8.2f} {statistics.median(bases['rx_hz'].values()):8.2f} "
          f"{statistics.median(bases['rx_late_hz'].values()):8.2f} "
          f"{med['jitter_p50_ms']:8.3f} {med['jitter_p99_ms']:8.3f} {med['latency_p50_ms']:8.3f} "
          f"{med['latency_p99_ms']:8.3f} {med['cpu_pct']:6.2f} {med['process_cpu_pct']:7.2f}")
    checks = [("rate within 200 Hz +- 1 %", all(abs(r["rate_hz"] - 200.0) <= 2.0 for r in rows)),
              ("jitter p99 <= 1 ms", all(r["jitter_p99_ms"] <= 1.0 for r in rows)),
              ("latency p99 <= 5 ms", all(r["latency_p99_ms"] <= 5.0 for r in rows)),
              ("driver CPU <= 5 % of a core", all(r["cpu_pct"] <= 5.0 for r in rows)),
              ("no feedback fault", all(r["feedback_faults"] == 0 for r in rows))]
    for label, ok in checks:
        print(f"  {'PASS' if ok else 'FAIL'}  {label} (every driver)")
    print(f"  fake bases process: {bases['cpu_pct']:.1f} % of a core for {len(channels)} bases; "
          f"broker: {bases['broker_cpu_pct']:.1f} %")
    if args.json:
        doc = {"rate_hz": [r["rate_hz"] for r in rows], "jitter_p99_ms": [r["jitter_p99_ms"] for r in rows],
               "latency_p99_ms": [r["latency_p99_ms"] for r in rows],
               "cpu_per_driver": [r["cpu_pct"] for r in rows],
               "feedback_faults": [r["feedback_faults"] for r in rows],
               "halted_pct": [r["halted_pct"] for r in rows], "load": args.load}
        with open(args.json, "w", encoding="utf-8") as stream:
            json.dump(doc, stream, indent=1)
        print(f"wrote {args.json}")


def _broker_worker(channels: List[str], results) -> None:
    from ..can.broker import BrokerThread

    with BrokerThread(0, channels) as broker:
        results.put(broker.port)
        while True:
            time.sleep(1.0)


def _busy_worker(go, window) -> None:
    go.wait()
    while time.time() < window[1]:
        sum(i * i for i in range(10000))


def _sleep_until(wall: float) -> None:
    time.sleep(max(0.0, wall - time.time()))


def _proc_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _bases_worker(port: int, broker_pid: int, channels: List[str], window, go, results) -> None:
    from ..can.broker import client_params
    from ..can.bus import open_bus
    from ..can.config import FakeBaseConfig
    from ..can.fake_base import FakeBase

    buses = [open_bus(client_params(port, ch))
             for ch in channels]
    bases = [FakeBase(bus, FakeBaseConfig()).start() for bus in buses]
    try:
        results.put({"ready": "bases"})
        go.wait()
        t_start, t_end = window[0], window[1]
        _sleep_until(t_start)
        before, cpu0, broker0 = [b.state().commands_received for b in bases], _proc_cpu_s(), _cpu_of(broker_pid)
        _sleep_until(t_end)
        after, cpu1, broker1 = [b.state().commands_received for b in bases], _proc_cpu_s(), _cpu_of(broker_pid)
        time.sleep(1.0)  # what arrives late still counts in rx+1s; the drivers stop first
        drained = [b.state().commands_received for b in bases]
    finally:
        for base in bases:
            base.close()
        for bus in buses:
            bus.shutdown()
    span = t_end - t_start
    results.put({"who": "bases", "rx_hz": {ch: (a - b) / span for ch, a, b in zip(channels, after, before)},
                 "rx_late_hz": {ch: (d - b) / span for ch, d, b in zip(channels, drained, before)},
                 "cpu_pct": 100.0 * (cpu1 - cpu0) / span,
                 "broker_cpu_pct": 100.0 * (broker1 - broker0) / span})


def _percentile(values: np.ndarray, q: float) -> float:
    """The q-th percentile, NaN when there are no samples (a driver that never ran)."""
    return float(np.percentile(values, q)) if len(values) else math.nan


def _cpu_of(pid: int) -> float:
    """CPU time [s] of process ``pid`` from /proc (0 where unreadable)."""
    import os

    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as stream:
            fields = stream.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return 0.0


def _driver_worker(port: int, channel: str, cmd_rate: float, phase_lock: bool, rt_priority: int,
                   window, go, results) -> None:
    from ..can.broker import client_params
    from ..can.bus import open_bus
    from ..can.config import DriverConfig
    from ..can.driver import BaseDriver, DriverState

    bus = open_bus(client_params(port, channel))
    driver = BaseDriver(bus, DriverConfig(timing_samples=100000, phase_lock=phase_lock,
                                          tx_realtime_priority=rt_priority)).start()
    try:
        deadline = time.monotonic() + 30.0
        while driver.state is not DriverState.RUNNING and time.monotonic() < deadline:
            time.sleep(0.01)
        results.put({"ready": channel})
        go.wait()
        t_start, t_end = window[0], window[1]
        faults0 = driver.status().counts["feedback_faults"]
        (cpu0, proc0), (cpu1, proc1), halted = _command(driver, cmd_rate, t_start, t_end)
        faults = driver.status().counts["feedback_faults"] - faults0
        periods = np.array(driver.periods_s) * 1e3
        latencies = np.array(driver.latencies_s) * 1e3
    finally:
        driver.close()
        bus.shutdown()
    span = t_end - t_start
    jitter = np.abs(periods - 5.0)
    results.put({"who": channel,
                 "rate_hz": float(len(periods) / (periods.sum() / 1e3)) if len(periods) else math.nan,
                 "jitter_p50_ms": _percentile(jitter, 50),
                 "jitter_p99_ms": _percentile(jitter, 99),
                 "latency_p50_ms": _percentile(latencies, 50),
                 "latency_p99_ms": _percentile(latencies, 99),
                 "cpu_pct": 100.0 * (cpu1 - cpu0) / span,
                 "process_cpu_pct": 100.0 * (proc1 - proc0) / span,
                 "feedback_faults": faults, "halted_pct": 100.0 * halted})


def _command(driver, cmd_rate: float, t_start: float, t_end: float):
    """Publish wheel commands at ``cmd_rate`` until ``t_end`` like a local planner; return the
    (driver-thread, process) CPU seconds at ``t_start`` and at ``t_end``, and the share of the
    commands given while the driver was not RUNNING (its base held at zero speed)."""
    from ..can.driver import DriverState

    period = 1.0 / cmd_rate
    tick = time.perf_counter()
    first = None
    given = halted = 0
    while True:
        now_wall = time.time()
        if first is None and now_wall >= t_start:
            driver.latencies_s.clear()
            driver.periods_s.clear()
            first = (driver.thread_cpu_s() or 0.0, _proc_cpu_s())
        if now_wall >= t_end:
            return first, (driver.thread_cpu_s() or 0.0, _proc_cpu_s()), halted / max(given, 1)
        if first is not None:
            given += 1
            halted += driver.state is not DriverState.RUNNING
        phase = 2.0 * math.pi * 0.2 * now_wall  # slowly varying, within every limit
        driver.set_wheel_command(0.4 + 0.1 * math.sin(phase), 0.4 - 0.1 * math.sin(phase))
        tick += period
        time.sleep(max(0.0, tick - time.perf_counter()))
