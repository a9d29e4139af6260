"""Benchmark: the platform's floor for a 1 kHz realtime deadline, without Python or DDS.

Compiles platform_jitter.c (gcc) and runs it: a C loop under SCHED_FIFO 30 with locked
memory sleeping to absolute 1 ms deadlines, --seconds long, --repeat times; prints the
share of wake-ups at most 1 ms late and the worst one. The realtime suite cannot be on time
more often than this on the same machine (on a VM the host's scheduling shows here).

Run:  python benchmarks/bench_platform_jitter.py [--seconds 20] [--repeat 3]   (as root for SCHED_FIFO)
"""
import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

SOURCE = Path(__file__).with_name('platform_jitter.c')


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--seconds', type=float, default=20.0, help='length of one run [s]')
    parser.add_argument('--repeat', type=int, default=3, help='runs')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        binary = Path(tmp) / 'platform_jitter'
        built = subprocess.run(['gcc', '-O2', '-o', str(binary), str(SOURCE)], capture_output=True, text=True)
        if built.returncode != 0:
            print(f'bench_platform_jitter: cannot build {SOURCE.name}: {built.stderr.strip()}', file=sys.stderr)
            return 1
        for run in range(args.repeat):
            periods = int(args.seconds * 1000)
            done = subprocess.run([str(binary), str(periods)], capture_output=True, text=True)
            found = re.search(r'later than 1 ms: (\d+), than 0.5 ms: (\d+), max ([0-9.]+) ms', done.stdout)
            if done.returncode != 0 or not found:
                print(f'run {run + 1}: failed: {done.stdout.strip()} {done.stderr.strip()}')
                continue
            late, late_half, worst = int(found.group(1)), int(found.group(2)), float(found.group(3))
            print(f'run {run + 1}: {periods} periods, on time (<= 1 ms late) {100 * (1 - late / periods):.3f} %, '
                  f'<= 0.5 ms {100 * (1 - late_half / periods):.3f} %, worst {worst:.3f} ms')
    return 0


if __name__ == '__main__':
    sys.exit(main())
