"""Benchmark: the platform's floor for a 1 kHz realtime deadline, without Python or DDS.

Compiles platform_jitter.c (gcc) and runs it: a C loop under SCHED_FIFO 30 with locked
memory sleeping to absolute 1 ms deadlines, --seconds long, --repeat times; prints the
share of wake-ups at most 1 ms late and the worst one. The realtime suite cannot be on time
more often than this on the same machine (on a VM the host's scheduling shows here).

Run:  python benchmarks/bench_platform_jitter.py [--seconds 20] [--repeat 3]   (as root for SCHED_FIFO)
"""
import argparse

from bench_common import BenchError, PlatformFloor, entry


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--seconds', type=float, default=20.0, help='length of one run [s]')
    parser.add_argument('--repeat', type=int, default=3, help='runs')
    args = parser.parse_args()
    floor = PlatformFloor()
    try:
        for run in range(args.repeat):
            try:
                on_time, on_time_half, worst = floor.run(args.seconds)
            except BenchError as error:
                print(f'run {run + 1}: failed: {error}')
                continue
            print(f'run {run + 1}: {int(args.seconds * 1000)} periods, on time (<= 1 ms late) '
                  f'{100 * on_time:.3f} %, <= 0.5 ms {100 * on_time_half:.3f} %, worst {worst:.3f} ms')
    finally:
        floor.close()
    return 0


if __name__ == '__main__':
    entry(main)
