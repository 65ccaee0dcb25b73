#!/bin/sh
# BROAD accuracy report driver: the table (qahrs-accuracy, with the fixed == double check) and
# the plot (plot_accuracy.py). Usage: run_report.sh TOOL PYTHON PLOT_PY OUT_DIR BROAD_DIR [MODE]
# Exit: the tool's status (0 ok, 1 failed check, 77 skipped: data or fixed code absent); a
# failing plot (no matplotlib?) is an error. MODE "target" (the accuracy_report build target)
# turns a skip into success after printing why.
tool=$1 py=$2 plot=$3 out=$4 broad=$5 mode=${6:-test}
mkdir -p "$out" || exit 1
"$tool" --broad-dir "$broad" --out-dir "$out" --check-fixed 0.05 --decimate 2,5
rc=$?
if [ $rc -eq 77 ] && [ ! -f "$out/accuracy_trace.csv" ]; then
    [ "$mode" = target ] && exit 0
    exit 77
fi
if [ -f "$out/accuracy_trace.csv" ]; then
    if ! "$py" "$plot" "$out/accuracy_trace.csv" "$out/accuracy_trace.png"; then
        echo "run_report.sh: plot failed ($py $plot)" >&2
        [ $rc -eq 0 ] && rc=1
    fi
fi
[ $rc -eq 77 ] && [ "$mode" = target ] && exit 0
exit $rc
