#!/bin/sh
# qahrs-magcal end to end: a simulated by-hand session as CSV (gauss, columns out of order) is
# calibrated and accepted, the counts version gives the same S and h, the header compiles-looking
# output is written, and a flat session is rejected with exit status 2.
set -eu
gen="$1"; cli="$2"; dir="$3"
mkdir -p "$dir"
"$gen" 7 gauss > "$dir/hand_gauss.csv"
"$gen" 7 counts > "$dir/hand_counts.csv"
"$gen" 7 counts flat > "$dir/flat.csv"
"$cli" --header "$dir/cal.h" --name MYCAL --eeprom "$dir/cal.eep" "$dir/hand_gauss.csv" | tee "$dir/out_gauss.txt"
"$cli" "$dir/hand_counts.csv" > "$dir/out_counts.txt"
grep -q "calibration accepted" "$dir/out_gauss.txt"
grep -q "(gauss)" "$dir/out_gauss.txt"
grep -q "(counts)" "$dir/out_counts.txt"
# same numbers from both unit conventions (S, h lines)
grep -A4 "^S " "$dir/out_gauss.txt" | grep -v input > "$dir/a"
grep -A4 "^S " "$dir/out_counts.txt" | grep -v input > "$dir/b"
cmp "$dir/a" "$dir/b"
grep "true hard iron" "$dir/hand_counts.csv"
grep -q "#define MYCAL_S_Q30" "$dir/cal.h"
grep -q "#define MYCAL_VALID 1" "$dir/cal.h"
# Intel HEX EEPROM image: 4 data records (16+16+16+12 bytes) + EOF, every line checksum 0, magic QM v1
cat "$dir/cal.eep"
[ "$(wc -l < "$dir/cal.eep")" -eq 5 ]
head -1 "$dir/cal.eep" | grep -q "^:10000000514D01"
tail -1 "$dir/cal.eep" | grep -q "^:00000001FF$"
while read -r l; do
  hex=${l#:}; sum=0; i=0
  while [ $i -lt ${#hex} ]; do sum=$(( (sum + 0x$(printf '%s' "$hex" | cut -c$((i+1))-$((i+2)))) & 255 )); i=$((i+2)); done
  [ "$sum" -eq 0 ] || { echo "bad Intel HEX checksum: $l"; exit 1; }
done < "$dir/cal.eep"
set +e
"$cli" "$dir/flat.csv" > "$dir/out_flat.txt"
st=$?
set -e
cat "$dir/out_flat.txt"
[ "$st" -eq 2 ]
echo "qahrs-magcal CLI test passed"
