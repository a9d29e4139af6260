#!/usr/bin/env bash
# Run the whole test suite against the built workspace (make test), in two tiers: the
# quick tier first (pytest -m "not ros and not slow": pure tests, no DDS, about a minute),
# and only when it passes the rest (-m "ros or slow": every test that starts ROS 2 nodes,
# and the pure tests that run subprocesses or clusters for seconds). Both collect pytest.ini's testpaths:
# tests/ and each package's tests beside it (src/*/test). Arguments go to both runs, e.g.
# scripts/test.sh -x or scripts/test.sh -k lockstep.
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
# shellcheck disable=SC1091
source scripts/env.sh

tier() {            # tier NAME MARKER ARGS...: pytest on one tier; none selected is no failure
    local name=$1 marker=$2 code=0
    shift 2
    echo "== $name tier: pytest -m '$marker'"
    python -m pytest -m "$marker" "$@" || code=$?
    if [ "$code" -ne 0 ] && [ "$code" -ne 5 ]; then      # 5: no test of this tier selected
        echo "== $name tier failed (exit $code)" >&2
        exit "$code"
    fi
}

tier quick 'not ros and not slow' "$@"
tier second 'ros or slow' "$@"
