#!/usr/bin/env bash
# Run the whole test suite against the built workspace (make test).
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
# shellcheck disable=SC1091
source scripts/env.sh
exec python -m pytest tests "$@"
