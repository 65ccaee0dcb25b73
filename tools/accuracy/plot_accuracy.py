#!/usr/bin/python3
"""Plot a qahrs-accuracy trace: roll/pitch/yaw of the estimates against the optical truth, and
the total attitude error over time. Usage: plot_accuracy.py TRACE.csv OUT.png

Needs numpy and matplotlib (Debian python3-matplotlib; run with /usr/bin/python3)."""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    src, out = sys.argv[1], sys.argv[2]
    with open(src) as f:
        title = f.readline().lstrip("# ").strip()
        header = f.readline().strip().split(",")
    d = np.genfromtxt(src, delimiter=",", skip_header=2, names=header)
    impls = [h[4:] for h in header if h.startswith("err_")]
    # runs are "<filter>_<impl>", e.g. marg_fixed, thf_double
    colours = {"marg": "C0", "imu": "C2", "thf": "C3", "thf-learn": "C1"}
    dashes = {"fixed": "-", "double": "--", "float": ":", "ref": "--"}

    def style(run):
        f, _, impl = run.rpartition("_")
        return colours.get(f, "C4"), dashes.get(impl, "-")

    def label(run):
        f, _, impl = run.rpartition("_")
        name = {"marg": "Madgwick", "imu": "Madgwick IMU", "thf": "THF",
                "thf-learn": "THF learn"}.get(f, f)
        return "%s %s" % (name, impl)
    t = d["t"]
    fig, ax = plt.subplots(4, 1, sharex=True, figsize=(11, 10))
    for i, ang in enumerate(["roll", "pitch", "yaw"]):
        ax[i].plot(t, d["truth_" + ang], color="k", lw=1.6, label="truth (optical)")
        for k in impls:
            c, ls = style(k)
            ax[i].plot(t, d[k + "_" + ang], color=c, ls=ls, lw=0.9, label=label(k))
        ax[i].set_ylabel(ang + " (deg)")
        ax[i].grid(alpha=0.3)
    ax[0].legend(loc="upper right", ncol=len(impls) + 1, fontsize=8)
    mov = d["movement"] > 0.5
    for k in impls:
        c, ls = style(k)
        e = d["err_" + k]
        ok = mov & np.isfinite(e)
        rmse = np.sqrt(np.mean(e[ok] ** 2)) if ok.any() else float("nan")
        ax[3].plot(t, e, color=c, ls=ls, lw=0.9, label="%s (RMSE %.2f deg, trace samples)" % (label(k), rmse))
    ymax = ax[3].get_ylim()[1]
    ax[3].fill_between(t, 0, ymax, where=mov, color="0.9", step="mid", label="scored (movement)")
    ax[3].set_ylim(0, ymax)
    ax[3].set_ylabel("total error (deg)")
    ax[3].set_xlabel("t (s)")
    ax[3].grid(alpha=0.3)
    ax[3].legend(loc="upper right", fontsize=8)
    fig.suptitle(title.split(";")[0] + ": estimates vs optical truth, Euler ZYX in NWU"
                 " (x north, y west, z up)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print("plot: " + out)


if __name__ == "__main__":
    main()
