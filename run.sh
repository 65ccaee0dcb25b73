#!/usr/bin/env bash
# qahrs front door. On a fresh Debian 12 machine each command installs what is missing first.
#   ./run.sh bench   build everything and print the simavr cycle benchmark report (main job)
#   ./run.sh test    build everything and run all tests (host, simavr, BROAD accuracy)
# Build directory: $QAHRS_BUILD_DIR (default: build); extra configure options: $QAHRS_CMAKE_ARGS.
set -euo pipefail
cd "$(dirname "$0")"
cmd=${1:-test}
case "$cmd" in
    bench | test) ;;
    -h | --help | help)
        sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'
        exit 0 ;;
    *) echo "run.sh: unknown command '$cmd' (use: bench | test)" >&2; exit 2 ;;
esac
bash scripts/deps.sh
B=${QAHRS_BUILD_DIR:-build}
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B "$B" -G Ninja ${QAHRS_CMAKE_ARGS:-}
cmake --build "$B" -j "$jobs"
if [ "$cmd" = test ]; then
    ctest --test-dir "$B" --output-on-failure -j "$jobs"
else
    cmake --build "$B" --target bench_report
fi
