#!/usr/bin/python3
"""Check that the PROGMEM tables in lib/src/qahrs_euler.c are exactly what
tests/conv/gen_euler_tables.py generates (the tables were pasted by hand, then clang-formatted,
so the comparison is by table: same declaration, same integers in the same order).

Usage: check_euler_tables.py GENERATOR QAHRS_EULER_C
Exit 0 when every table matches, 1 on any difference (the first differing entry is printed).
After a match, it also checks that it can fail: changing any one table's middle entry in the C
text by one must be reported as a difference (else exit 1)."""
import re
import subprocess
import sys

DECL = re.compile(r"static\s+const\s+([\w ]+?)\s+QAHRS_PROGMEM\s+(\w+)\[(\d+)\]\s*=\s*\{")
NUM = re.compile(r"-?\d+")


def tables(text):
    """{name: (type, declared length, [integers])} of every QAHRS_PROGMEM table in text."""
    out = {}
    for m in DECL.finditer(text):
        end = text.index("};", m.end())
        body = re.sub(r"/\*.*?\*/|//[^\n]*", "", text[m.end():end], flags=re.S)
        out[m.group(2)] = (" ".join(m.group(1).split()), int(m.group(3)),
                           [int(v) for v in NUM.findall(body)], (m.end(), end))
    return out


def compare(gen, src, quiet=False):
    """Number of differences between the generated tables and those in src."""
    bad = 0
    for name, (typ, n, vals, _) in gen.items():
        if name not in src:
            quiet or print("FAIL %s: not found in qahrs_euler.c" % name)
            bad += 1
            continue
        styp, sn, svals, _ = src[name]
        if (typ, n) != (styp, sn):
            quiet or print("FAIL %s: declared '%s [%d]', generator '%s [%d]'" % (name, styp, sn, typ, n))
            bad += 1
        if vals != svals:
            k = next((i for i in range(min(len(vals), len(svals))) if vals[i] != svals[i]),
                     min(len(vals), len(svals)))
            quiet or print("FAIL %s: %d vs %d integers; first difference at integer %d: "
                           "qahrs_euler.c %s, generator %s"
                           % (name, len(svals), len(vals), k,
                              svals[k] if k < len(svals) else "(none)",
                              vals[k] if k < len(vals) else "(none)"))
            bad += 1
        elif not quiet:
            print("ok   %-10s %-16s [%3d]: %4d integers identical" % (name, typ, n, len(vals)))
    return bad


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    gen_text = subprocess.run([sys.executable, sys.argv[1]], check=True, capture_output=True,
                              text=True).stdout
    c_text = open(sys.argv[2]).read()
    gen = tables(gen_text)
    if not gen:
        print("FAIL: the generator printed no tables")
        return 1
    if compare(gen, tables(c_text)):
        print("FAIL: lib/src/qahrs_euler.c's tables differ from %s (regenerate and paste)"
              % sys.argv[1])
        return 1
    # The check must be able to fail: bump one entry of each table in a copy of the C text.
    src = tables(c_text)
    for name in gen:
        lo, hi = src[name][3]
        nums = list(NUM.finditer(c_text, lo, hi))
        m = nums[len(nums) // 2]
        mutated = c_text[:m.start()] + str(int(m.group()) + 1) + c_text[m.end():]
        if compare(gen, tables(mutated), quiet=True) == 0:
            print("FAIL: changing %s entry '%s' by one went unnoticed" % (name, m.group()))
            return 1
    print("all %d tables match the generator; a one-unit change in any of them is detected"
          % len(gen))
    return 0


sys.exit(main())
