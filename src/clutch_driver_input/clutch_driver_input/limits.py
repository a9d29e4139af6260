"""Documented limits of profile files: a file beyond them is rejected, never half-read.

1 MS at 1 kHz is 1000 s of input, far beyond a take-off; the limits exist so that a wrong
file (a log, a binary) fails fast with a clear message instead of exhausting memory.
"""

MAX_CSV_BYTES = 16 * 1024 * 1024        # CSV profile / pedal curve file size [byte]
MAX_YAML_BYTES = 1024 * 1024            # YAML profile file size [byte] (PyYAML is slow; put long tables in CSV)
MAX_SAMPLES = 1_000_000                 # samples of one profile, after expanding repeats
MAX_REPEAT_COUNT = 10_000               # engagements in one repeated sequence
MAX_CLAMP_LOAD_N = 1.0e6                # sanity bound on a clamp load [N] (a typo guard, not a clutch limit)
