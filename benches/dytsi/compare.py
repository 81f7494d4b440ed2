"""The dycurv/DYTSI comparison table from the runs of compare.sh.

Usage: python3 compare.py DYTSI_RUNS DYCURV_RUNS OUT_DIR MACHINE

DYTSI_RUNS holds DYTSI's Output/<case>/ folders and the CPU times <case>.cpu; DYCURV_RUNS
holds dycurv's output folders and their <name>.cpu. Writes OUT_DIR/comparison.md (the table
the README shows), OUT_DIR/comparison.json and OUT_DIR/transient.csv (the plotted histories).
Everything is computed here from the two programs' own outputs; nothing is tuned.
"""
import csv
import json
import os
import subprocess
import sys

import dytsi_output as dy

# Each rule is stated once and applied to both programs' outputs alike.
AMPLITUDE_TAIL = 2.0          # s: a dwell's amplitude is half the peak-to-peak of y over its last 2 s
ON_BRANCH_FRACTION = 0.1      # a speed is on the hunting branch while its largest amplitude is
                              # at least this fraction of the branch's largest
QUASI_STATIC_TAIL = 2.0       # s: quasi-static curving values are means over the last 2 s
NEUTRAL_DAMPING = 1e-5        # |zeta| below this: a neutral mode, left out (as dycurv stability)
CURVE_SPEEDS = (10, 20, 30, 40)


def cpu(path):
    try:
        with open(path) as f:
            return float(f.read().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def read_csv(path):
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        cols = {h.split(" [")[0]: [] for h in header}
        names = [h.split(" [")[0] for h in header]
        for row in r:
            for n, v in zip(names, row):
                try:
                    cols[n].append(float(v))
                except ValueError:
                    cols[n].append(float("nan"))
    return cols


def interp(t, ts, ys):
    """Linear interpolation of (ts, ys) at t (ts increasing)."""
    lo, hi = 0, len(ts) - 1
    if t <= ts[0]:
        return ys[0]
    if t >= ts[-1]:
        return ys[-1]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    w = (t - ts[lo]) / (ts[hi] - ts[lo])
    return ys[lo] + w * (ys[hi] - ys[lo])


def transient(d_runs, y_runs, out):
    d = dy.read(os.path.join(d_runs, "Output/transient/output.dat"))
    y = read_csv(os.path.join(y_runs, "transient/history.csv"))
    td = d["Time"]
    yd = d[dy.WHEELSETS[2][1] + "::Y"]
    ty = y["t"]
    yy = [v * 1e-3 for v in y["ws3.y"]]
    amp = max(abs(v) for v in yd)
    diffs = [abs(interp(t, ty, yy) - v) for t, v in zip(td, yd)]
    k = max(range(len(diffs)), key=diffs.__getitem__)
    with open(os.path.join(out, "transient.csv"), "w") as f:
        f.write("t [s],DYTSI ws3.y [mm],dycurv ws3.y [mm]\n")
        for t, v in zip(td, yd):
            f.write("%.4f,%.6f,%.6f\n" % (t, v * 1e3, interp(t, ty, yy) * 1e3))
    res = {"largest_amplitude_m": amp, "largest_difference_m": diffs[k],
           "at_s": td[k], "fraction": diffs[k] / amp}
    # accuracy: each program against its own tight-tolerance reference
    ref_path = os.path.join(d_runs, "Output/transient-ref/output.dat")
    if os.path.exists(ref_path):
        r = dy.read(ref_path)
        yr = r[dy.WHEELSETS[2][1] + "::Y"]
        res["dytsi_error_m"] = max(abs(interp(t, r["Time"], yr) - v) for t, v in zip(td, yd))
    yref = os.path.join(y_runs, "transient-ref/history.csv")
    if os.path.exists(yref):
        r = read_csv(yref)
        yr = [v * 1e-3 for v in r["ws3.y"]]
        res["dycurv_error_m"] = max(abs(interp(t, r["t"], yr) - interp(t, ty, yy)) for t in td)
    return res


def eigenvalues(files, tool):
    out = subprocess.run([tool] + files, check=True, capture_output=True, text=True).stdout
    rows = list(csv.DictReader(out.splitlines()))
    by = {}
    for r in rows:
        by.setdefault(r["file"], []).append(r)
    return by


def dytsi_linear(d_runs, tool):
    """DYTSI's linear critical speed and frequency from its own Jacobians (one dump per speed
    after a step of 1e-6 s from the centred state; the second of each speed's two)."""
    folder = os.path.join(d_runs, "Output/linear")
    cols = dy.read(os.path.join(folder, "output.dat"))
    speeds = [cols["ExternalComponents::V"][rows[0]] for rows in dy.by_index(cols)]
    files = [os.path.join(folder, "Jacobians/jac-%d.dat" % (2 * (k + 1))) for k in range(len(speeds))]
    by = eigenvalues(files, tool)
    pts = []
    for v, f in zip(speeds, files):
        modes = [(float(r["damping_ratio"]), float(r["frequency_hz"])) for r in by[f]
                 if float(r["im"]) > 0 and abs(float(r["damping_ratio"])) >= NEUTRAL_DAMPING
                 and 0.1 <= float(r["frequency_hz"]) <= 30.0]
        pts.append((v, min(modes)))
    for (v0, (z0, f0)), (v1, (z1, f1)) in zip(pts, pts[1:]):
        if z0 >= 0 > z1:
            vc = v0 + (v1 - v0) * z0 / (z0 - z1)
            return vc, f0 + (f1 - f0) * (vc - v0) / (v1 - v0)
    return None, None


def dycurv_linear(y_runs):
    with open(os.path.join(y_runs, "linear/stability.json")) as f:
        s = json.load(f)
    m = s.get("critical_mode") or {}
    return s.get("critical_speed_m_per_s"), m.get("frequency_hz")


def on_branch(points):
    """The nonlinear critical speed of a down branch [(speed, [amplitudes])]: the lowest speed
    reached while the largest amplitude stays at least ON_BRANCH_FRACTION of the branch's
    largest (the last speed before the limit cycle collapses)."""
    top = max(max(a) for _, a in points)
    last = None
    for v, a in points:
        if max(a) >= ON_BRANCH_FRACTION * top:
            last = v
        else:
            break
    return last


def dycurv_branch(y_runs, name):
    c = read_csv(os.path.join(y_runs, "nonlinear/bifurcation.csv"))
    pts = []
    for k, b in enumerate(c["branch"]):
        if (b == 1.0) == (name == "down"):
            pts.append((c["speed"][k] / 3.6, [c["ws%d.amplitude" % i][k] * 1e-3 for i in range(1, 5)]))
    return pts


def nonlinear(d_runs, y_runs):
    d = dy.sweep_amplitudes(dy.read(os.path.join(d_runs, "Output/down/output.dat")), AMPLITUDE_TAIL)
    y = dycurv_branch(y_runs, "down")
    vd, vy = on_branch(d), on_branch(y)
    res = {"dytsi_critical_m_per_s": vd, "dycurv_critical_m_per_s": vy, "amplitudes": [],
           # a branch still hunting at the last speed it reached: the critical speed is below it
           "dytsi_below": bool(d) and vd == d[-1][0],
           "dycurv_below": bool(y) and vy == y[-1][0]}
    yd = {round(v, 3): a for v, a in y}
    if vd is not None and vy is not None:
        top = d[0][0]
        for v in sorted({round(top - 5), round(0.5 * (top + max(vd, vy))), round(max(vd, vy) + 3)},
                        reverse=True):
            a_d = next((a for s, a in d if abs(s - v) < 1e-6), None)
            a_y = yd.get(round(float(v), 3))
            if a_d and a_y:
                res["amplitudes"].append({"speed_m_per_s": v, "dytsi_m": a_d, "dycurv_m": a_y})
    return res


def curve(d_runs, y_runs):
    rows = []
    for v in CURVE_SPEEDS:
        d = dy.read(os.path.join(d_runs, "Output/curve-%d/output.dat" % v))
        t_end = d["Time"][-1]
        keep = [k for k, t in enumerate(d["Time"]) if t >= t_end - QUASI_STATIC_TAIL and d["Index"][k] >= 1]
        y = read_csv(os.path.join(y_runs, "curve-%d/history.csv" % v))
        ty = y["t"][-1]
        keep_y = [k for k, t in enumerate(y["t"]) if t >= ty - QUASI_STATIC_TAIL]
        mean = lambda xs, ks: sum(xs[k] for k in ks) / len(ks)
        for i, (ws, name) in enumerate(dy.WHEELSETS):
            yd = mean(d[name + "::Y"], keep)
            yy = mean(y[ws + ".y"], keep_y) * 1e-3
            n = {}
            for side, key in (("left", "LEFT"), ("right", "RIGHT")):
                ny, nz = d[name + "::N-%s-NY" % key], d[name + "::N-%s-NZ" % key]
                nd = sum((ny[k] ** 2 + nz[k] ** 2) ** 0.5 for k in keep) / len(keep)
                n[side] = (nd, mean(y["%s.contact.%s.normal_tread" % (ws, side)], keep_y))
            rows.append({"speed": v, "wheelset": ws, "y_dytsi": yd, "y_dycurv": yy,
                         "n_left": n["left"], "n_right": n["right"]})
    return rows


def curve_lines(cv, corrected):
    """The curve rows of the table: per speed, the leading (ws1, ws3) and trailing (ws2, ws4)
    wheelsets' mean lateral offsets and the outer and inner wheels' mean normal forces (DYTSI
    makes both bogies curve alike, see README item 4), and the largest single-wheelset
    difference; the normal forces also against the corrected DYTSI where it ran."""
    out = []
    mean = lambda xs: sum(xs) / len(xs)
    for v in CURVE_SPEEDS:
        rows = [r for r in cv if r["speed"] == v]
        for label, wss in (("leading wheelsets' (ws1, ws3)", ("ws1", "ws3")),
                           ("trailing wheelsets' (ws2, ws4)", ("ws2", "ws4"))):
            rs = [r for r in rows if r["wheelset"] in wss]
            d, y = mean([r["y_dytsi"] for r in rs]) * 1e3, mean([r["y_dycurv"] for r in rs]) * 1e3
            out.append("| 1600 m curve %d m/s: %s mean lateral offset (mm) | %.3f | %.3f | %+.1f %% | 2 %% |"
                       % (v, label, d, y, pct(y, d)))
        worst = max(rows, key=lambda r: abs(r["y_dycurv"] - r["y_dytsi"]))
        out.append("| 1600 m curve %d m/s: largest single-wheelset offset difference (%s, mm) | %.3f | %.3f | %+.1f %% | |"
                   % (v, worst["wheelset"], worst["y_dytsi"] * 1e3, worst["y_dycurv"] * 1e3,
                      pct(worst["y_dycurv"], worst["y_dytsi"])))
        for side, name in (("left", "outer (left)"), ("right", "inner (right)")):
            d = mean([r["n_" + side][0] for r in rows]) / 1e3
            y = mean([r["n_" + side][1] for r in rows]) / 1e3
            line = "| 1600 m curve %d m/s: %s wheels' mean normal force (kN) | %.2f | %.2f | %+.2f %% | 2 %% |" % (
                v, name, d, y, pct(y, d))
            out.append(line)
            if corrected:
                rc = [r for r in corrected if r["speed"] == v]
                c = mean([r["n_" + side][0] for r in rc]) / 1e3
                out.append("| ... against DYTSI corrected | %.2f | %.2f | %+.2f %% | 2 %% |" % (c, y, pct(y, c)))
    return out


def pct(a, b):
    return 100.0 * (a - b) / abs(b) if b else float("nan")


def main():
    d_runs, y_runs, out, machine = sys.argv[1:5]
    tool = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../target/debug/examples/matrix_eigenvalues")
    os.makedirs(out, exist_ok=True)
    res = {"machine": machine}
    lines = ["Machine: %s. Generated by `benches/dytsi/compare.sh`; the DYTSI runs are DYTSI's own "
             "(its shipped solver settings unless stated), the dycurv runs use "
             "`models/cooperrider-dytsi-table.ron`." % machine, ""]
    lines += ["| quantity | DYTSI | dycurv | difference | target |", "|---|---|---|---|---|"]
    tr = transient(d_runs, y_runs, out)
    res["transient"] = tr
    lines.append("| transient 40 m/s, TL (ws3) lateral displacement: largest difference over 10 s / "
                 "largest amplitude (%.1f mm) | | | %.2f %% (at %.2f s) | 2 %% |"
                 % (tr["largest_amplitude_m"] * 1e3, 100 * tr["fraction"], tr["at_s"]))
    corrected = os.path.join(os.path.dirname(d_runs.rstrip("/")), "dytsi-corrected")
    ref_c = os.path.join(corrected, "Output/transient-ref/output.dat")
    if os.path.exists(ref_c):
        r = dy.read(ref_c)
        yr = r[dy.WHEELSETS[2][1] + "::Y"]
        y = read_csv(os.path.join(y_runs, "transient/history.csv"))
        yy = [v * 1e-3 for v in y["ws3.y"]]
        worst = max(abs(interp(t, y["t"], yy) - v) for t, v in zip(r["Time"], yr))
        tr["largest_difference_to_corrected_m"] = worst
        lines.append("| ... against DYTSI corrected (its BDF at abs 1e-10) | | | %.3f %% (%.1f um) | 2 %% |"
                     % (100 * worst / tr["largest_amplitude_m"], worst * 1e6))
    if "dytsi_error_m" in tr and "dycurv_error_m" in tr:
        lines.append("| transient: each program's error against its own tight-tolerance run (um) | %.1f | %.1f | | |"
                     % (tr["dytsi_error_m"] * 1e6, tr["dycurv_error_m"] * 1e6))
    vd, fd = dytsi_linear(d_runs, tool)
    vy, fy = dycurv_linear(y_runs)
    res["linear"] = {"dytsi_m_per_s": vd, "dytsi_hz": fd, "dycurv_m_per_s": vy, "dycurv_hz": fy}
    if vd and vy:
        lines.append("| linear critical speed (m/s) | %.2f | %.2f | %+.2f %% | 0.5 %% |" % (vd, vy, pct(vy, vd)))
        lines.append("| its frequency (Hz) | %.3f | %.3f | %+.2f %% | 0.5 %% |" % (fd, fy, pct(fy, fd)))
    if os.path.exists(os.path.join(corrected, "Output/linear/output.dat")):
        vc, fc = dytsi_linear(corrected, tool)
        res["linear"].update({"dytsi_corrected_m_per_s": vc, "dytsi_corrected_hz": fc})
        if vc and vy:
            lines.append("| linear critical speed, DYTSI with its three unphysical terms corrected "
                         "(benches/dytsi/README.md) (m/s) | %.2f | %.2f | %+.2f %% | 0.5 %% |" % (vc, vy, pct(vy, vc)))
            lines.append("| its frequency (Hz) | %.3f | %.3f | %+.2f %% | 0.5 %% |" % (fc, fy, pct(fy, fc)))
    nl = nonlinear(d_runs, y_runs)
    res["nonlinear"] = nl
    if nl["dytsi_critical_m_per_s"] and nl["dycurv_critical_m_per_s"]:
        fmt = lambda v, below: ("below %.0f (still hunting where the run stopped)" % v) if below else "%.0f" % v
        diff = ("%+.0f m/s" % (nl["dycurv_critical_m_per_s"] - nl["dytsi_critical_m_per_s"])
                if not (nl["dytsi_below"] or nl["dycurv_below"]) else
                "more than %+.0f m/s" % (nl["dycurv_critical_m_per_s"] - nl["dytsi_critical_m_per_s"]))
        lines.append("| nonlinear critical speed, continuation down, 10 s per 1 m/s (m/s) | %s | %s | %s | 1 m/s |"
                     % (fmt(nl["dytsi_critical_m_per_s"], nl["dytsi_below"]),
                        fmt(nl["dycurv_critical_m_per_s"], nl["dycurv_below"]), diff))
    for a in nl["amplitudes"]:
        for i in range(4):
            lines.append("| limit cycle at %d m/s, ws%d amplitude (mm) | %.3f | %.3f | %+.2f %% | 3 %% |"
                         % (a["speed_m_per_s"], i + 1, a["dytsi_m"][i] * 1e3, a["dycurv_m"][i] * 1e3,
                            pct(a["dycurv_m"][i], a["dytsi_m"][i])))
    short = os.path.join(corrected, "Output/down-short/output.dat")
    if os.path.exists(short):
        dc = dy.sweep_amplitudes(dy.read(short), AMPLITUDE_TAIL)
        yd = {round(v, 3): a for v, a in dycurv_branch(y_runs, "down")}
        res["nonlinear"]["amplitudes_corrected"] = []
        for v in (125.0, 120.0, 115.0):
            a_d = next((a for s, a in dc if abs(s - v) < 1e-6), None)
            a_y = yd.get(round(v, 3))
            if a_d and a_y:
                res["nonlinear"]["amplitudes_corrected"].append({"speed_m_per_s": v, "dytsi_m": a_d, "dycurv_m": a_y})
                for i in range(4):
                    lines.append("| limit cycle at %d m/s, ws%d amplitude, against DYTSI corrected (mm) | %.3f | %.3f | %+.2f %% | 3 %% |"
                                 % (v, i + 1, a_d[i] * 1e3, a_y[i] * 1e3, pct(a_y[i], a_d[i])))
    cv = curve(d_runs, y_runs)
    res["curve"] = cv
    corrected_curve = None
    if os.path.exists(os.path.join(corrected, "Output/curve-10/output.dat")):
        corrected_curve = curve(corrected, y_runs)
        res["curve_dytsi_corrected"] = corrected_curve
    lines += curve_lines(cv, corrected_curve)
    costs = [("transient, 10 s", "transient", "transient"),
             ("straight-track sweep up, 20-160 m/s, 10 s each (141 runs)", "up", "up"),
             ("continuation down, 10 s per 1 m/s from 130 m/s (dycurv to 20 m/s, 111 speeds; DYTSI "
              "as far as its run went, see the row above)", "down", "nonlinear")]
    res["cpu_s"] = {}
    for label, dcase, ycase in costs:
        cd, cy = cpu(os.path.join(d_runs, dcase + ".cpu")), cpu(os.path.join(y_runs, ycase + ".cpu"))
        if cd is None and dcase == "up":
            sample = cpu(os.path.join(d_runs, "up-sample.cpu"))
            if sample is not None:
                cd = sample * 141.0 / 15.0
                label += ", DYTSI's estimated from every tenth speed (x 141/15)"
        res["cpu_s"][dcase] = {"dytsi": cd, "dycurv": cy}
        if cd and cy:
            lines.append("| CPU time: %s (s) | %.1f | %.2f | %.0f times faster | |" % (label, cd, cy, cd / cy))
    with open(os.path.join(out, "comparison.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(out, "comparison.json"), "w") as f:
        json.dump(res, f, indent=1)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
