#!/bin/sh
# BROAD accuracy report driver: the table (qahrs-accuracy, with the fixed == double check) and
# the plot (plot_accuracy.py). Usage: run_report.sh TOOL PYTHON PLOT_PY OUT_DIR BROAD_DIR [MODE]
# Exit: the tool's status (0 ok, 1 failed check, 77 skipped: data or fixed code absent); a
# failing plot (no matplotlib?) is an error. MODE "target" (the accuracy_report build target)
# turns a skip into success after printing why.
tool=$1 py=$2 plot=$3 out=$4 broad=$5 mode=${6:-test}
mkdir -p "$out" || exit 1
rm -f "$out"/accuracy_trace_*.csv
"$tool" --broad-dir "$broad" --out-dir "$out" --check-fixed 0.05 --decimate 2,5
rc=$?
rm -f "$out"/accuracy_trace_*.png
traces=$(ls "$out"/accuracy_trace_*.csv 2>/dev/null)
if [ $rc -eq 77 ] && [ -z "$traces" ]; then
    [ "$mode" = target ] && exit 0
    exit 77
fi
for tr in $traces; do
    if ! "$py" "$plot" "$tr" "${tr%.csv}.png"; then
        echo "run_report.sh: plot failed ($py $plot $tr)" >&2
        [ $rc -eq 0 ] && rc=1
    fi
done
[ $rc -eq 77 ] && [ "$mode" = target ] && exit 0
exit $rc
