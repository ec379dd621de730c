#!/bin/sh
# The soak (issue 13, docs/faults.md "Soak"): the real-time teacher loop (deploy/soak.yaml) for an
# hour on DDS domain 5, sampled every 10 s; bench/soak/soak.py --help for what it measures.
#   bench/soak/run.sh [BUILD] [-- soak.py options]     SOAK_S=120 for a quick check
# Environment: SOAK_S (seconds, default 3600), SOAK_EVERY_S (default 10), SOAK_DOMAIN (default 5).
set -e
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../../build/release}
[ $# -gt 0 ] && shift
[ "$1" = "--" ] && shift
exec /usr/bin/python3 "$here/soak.py" --build "$build" "$@"
