"""Start-up time of ``hdgis --help`` and of every ``hdgis CMD --help``, as a user runs them.

Each is a whole process (interpreter start, imports, click), timed best of ``--runs``,
beside the bare interpreter (``python -c pass``) as the floor; the goal is 0.15 s
(issue 17). Prints the load average too: on a loaded machine every figure, the floor
included, grows with it. What each command imports is checked by
tests/test_cli_startup.py; this script only times.

    python bench/startup_bench.py [--runs 5]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

GOAL_S = 0.15


def command_line() -> tuple[list[str], str]:
    """The ``hdgis`` console script beside this interpreter, else the same entry point via -c."""
    script = Path(sys.executable).parent / "hdgis"
    if script.exists():
        return [sys.executable, str(script)], str(script)
    return [sys.executable, "-c", "from hdgis.cli.main import cli; cli()"], "python -c 'cli()'"


def best_of(args: list[str], runs: int, env: dict[str, str]) -> tuple[float, float]:
    """Best wall seconds and best CPU seconds (user + system) of ``runs`` runs of ``args``.

    The CPU time is what the process itself spent: on a busy machine it stays near what
    the wall time would be on an idle one, while the wall time also counts the wait.
    """
    wall = cpu = float("inf")
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.perf_counter()
        subprocess.run(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        wall = min(wall, time.perf_counter() - started)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = min(cpu, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="Runs per command; the best is printed.")
    options = parser.parse_args()
    from hdgis.cli.main import SUBCOMMANDS

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))}
    hdgis, shown = command_line()
    print(f"start-up, best of {options.runs}, via {shown}; load average {os.getloadavg()[0]:.2f} "
          f"on {os.cpu_count()} CPUs")
    print(f"  {'':<24} {'wall':>7} {'CPU':>7}")
    floor, floor_cpu = best_of([sys.executable, "-c", "pass"], options.runs, env)
    print(f"  {'python -c pass':<24} {floor:6.3f}s {floor_cpu:6.3f}s  (the interpreter alone)")
    worst = worst_cpu = 0.0
    for name in ("", *SUBCOMMANDS):
        wall, cpu = best_of([*hdgis, *([name] if name else []), "--help"], options.runs, env)
        worst, worst_cpu = max(worst, wall), max(worst_cpu, cpu)
        print(f"  {('hdgis ' + name + ' --help').replace('  ', ' '):<24} {wall:6.3f}s {cpu:6.3f}s  "
              f"({wall - floor:+.3f} s wall over the interpreter)")
    for what, value in (("wall", worst), ("CPU", worst_cpu)):
        print(f"slowest {what} {value:.3f} s: {'meets' if value <= GOAL_S else 'misses'} the {GOAL_S} s goal")


if __name__ == "__main__":
    main()
