"""What the `snakemake` process itself costs while the jobs run: its own CPU seconds (not its
jobs'), its peak thread count, and the run's wall time, for a preset run with each
`--max-jobs-per-timespan` given.

    python benchmarks/scheduler_overhead.py [--configfile workflow/presets/smoke.yaml] [-j 2]
        [--timespans 100/1s profile]

`profile` runs with what the workflow profile (workflow/profiles/default/profile.yaml) sets;
any other value is passed on the command line, which overrides the profile (100/1s is
Snakemake's own default). Each run is one `snakemake -j N all` from an empty working directory
of its own, one after another, so give the machine to it. Why this matters: while jobs wait for
a free core, Snakemake's job rate limiter re-arms a timer of one timespan on every scheduling
pass, and every finished job starts another such chain, so the passes per second grow with the
jobs done (docs/performance.md, "The scheduler's own cost").
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from planner_throughput import cpu_model  # beside this script

ROOT = Path(__file__).resolve().parents[1]

# Runs snakemake's CLI in this process and, at exit, writes the process's own CPU time
# (RUSAGE_SELF: its threads, not its children, i.e. not the jobs) to the file named first.
WRAPPER = textwrap.dedent("""
    import atexit, resource, sys
    out = sys.argv.pop(1)
    def report():
        usage = resource.getrusage(resource.RUSAGE_SELF)
        open(out, "w").write(f"{usage.ru_utime + usage.ru_stime}\\n")
    atexit.register(report)
    from snakemake.cli import main
    sys.argv[0] = "snakemake"
    main()
""")


def threads_of(pid: int) -> int:
    try:
        for line in open(f"/proc/{pid}/status"):
            if line.startswith("Threads:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def run(configfile: Path, jobs: int, timespan: str) -> dict:
    with tempfile.TemporaryDirectory(prefix="scheduler_overhead_") as workdir:
        cpu_file = Path(workdir) / "snakemake_cpu_s"
        command = [sys.executable, "-c", WRAPPER, str(cpu_file), "-j", str(jobs),
                   "--directory", workdir, "--configfile", str(configfile), "all"]
        if timespan != "profile":
            command += ["--max-jobs-per-timespan", timespan]
        log = Path(workdir) / "snakemake.log"  # a file, not a pipe nobody reads while it runs
        start = time.perf_counter()
        with open(log, "w") as output:
            process = subprocess.Popen(command, cwd=ROOT, stdout=output, stderr=subprocess.STDOUT)
            peak_threads = 0
            while process.poll() is None:
                peak_threads = max(peak_threads, threads_of(process.pid))
                time.sleep(0.5)
        wall = time.perf_counter() - start
        if process.returncode != 0:
            raise SystemExit(f"snakemake with --max-jobs-per-timespan {timespan} failed "
                             f"(exit {process.returncode}):\n{log.read_text()[-3000:]}")
        return {"timespan": timespan, "wall_s": wall, "snakemake_cpu_s": float(cpu_file.read_text()),
                "peak_threads": peak_threads}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--configfile", type=Path, default=ROOT / "workflow/presets/smoke.yaml")
    parser.add_argument("-j", "--jobs", type=int, default=2)
    parser.add_argument("--timespans", nargs="+", default=["100/1s", "profile"])
    args = parser.parse_args()
    print(f"cpu: {cpu_model()}; preset {args.configfile.name}, snakemake -j {args.jobs}")
    print(f"{'max-jobs-per-timespan':>22} {'wall s':>8} {'snakemake CPU s':>16} {'of wall':>8} "
          f"{'peak threads':>13}")
    for timespan in args.timespans:
        row = run(args.configfile.resolve(), args.jobs, timespan)
        print(f"{row['timespan']:>22} {row['wall_s']:8.1f} {row['snakemake_cpu_s']:16.1f} "
              f"{row['snakemake_cpu_s'] / row['wall_s']:8.0%} {row['peak_threads']:13d}",
              flush=True)


if __name__ == "__main__":
    main()
