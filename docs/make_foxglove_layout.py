"""Write the Foxglove layout the project ships (src/clutch_bag/config/
clutch_hil.foxglove-layout.json) and docs/foxglove_layout.png, its panels drawn from a real
bag: the paper's engagement (engagement_new, lockstep) run through the node suite, or a
bag you name.

    source scripts/env.sh && python docs/make_foxglove_layout.py [BAG]
"""
import subprocess
import sys
import tempfile
from pathlib import Path

from ament_index_python.packages import get_package_prefix

from clutch_bag.foxglove_layout import layout_json, preview

HERE = Path(__file__).resolve().parent
LAYOUT = HERE.parent / 'src' / 'clutch_bag' / 'config' / 'clutch_hil.foxglove-layout.json'


def main():
    LAYOUT.write_text(layout_json())
    with tempfile.TemporaryDirectory() as tmp:
        if len(sys.argv) > 1:
            bag = Path(sys.argv[1])
        else:
            run_suite = Path(get_package_prefix('clutch_bringup')) / 'lib' / 'clutch_bringup' / 'run_suite'
            subprocess.run([str(run_suite), 'engagement_new', '--output-dir', tmp, '--name', 'run'],
                           check=True, stdout=subprocess.DEVNULL)
            bag = Path(tmp) / 'run'
        preview(bag, HERE / 'foxglove_layout.png')
    print(f'wrote {LAYOUT} and {HERE / "foxglove_layout.png"}')


if __name__ == '__main__':
    main()
