"""Readers of DYTSI's output files (output.dat, Jacobians/jac-K.dat) for compare.py."""
import re

WHEELSETS = [
    ("ws1", "Leading Bogie - Leading Wheelset"),
    ("ws2", "Leading Bogie - Trailing Wheelset"),
    ("ws3", "Trailing Bogie - Leading Wheelset"),
    ("ws4", "Trailing Bogie - Trailing Wheelset"),
]


def read(path):
    """The columns of a DYTSI output.dat by name, {name: [values]}, with the component ids
    DYTSI numbers on through the tests of one input (`[ID 7]`) left out of the names."""
    with open(path) as f:
        header = [re.sub(r"\[ID \d+\]", "", h.strip('"'))
                  for h in f.readline().rstrip("\n").rstrip("\t").split("\t")]
        cols = {h: [] for h in header}
        for line in f:
            parts = line.rstrip("\n").rstrip("\t").split("\t")
            if len(parts) != len(header):
                continue
            for h, v in zip(header, parts):
                cols[h].append(float(v))
    return cols


def by_index(cols):
    """Rows grouped by DYTSI's Index column (one group per speed of a sweep)."""
    groups = {}
    for k, i in enumerate(cols["Index"]):
        groups.setdefault(int(i), []).append(k)
    return [groups[i] for i in sorted(groups)]


def amplitude(values):
    """Half the peak-to-peak range."""
    return 0.5 * (max(values) - min(values))


def sweep_amplitudes(cols, tail):
    """Per speed of a sweep: (speed, [amplitude of each wheelset's y over the last `tail`
    seconds of the dwell])."""
    out = []
    groups = by_index(cols)
    dwell = max(cols["Time"][rows[-1]] for rows in groups)
    for rows in groups:
        t_end = cols["Time"][rows[-1]]
        if t_end < dwell - 1e-6:
            continue  # a speed still running (or stopped): not a complete dwell
        keep = [k for k in rows if cols["Time"][k] >= t_end - tail - 1e-9]
        v = cols["ExternalComponents::V"][rows[0]]
        out.append((v, [amplitude([cols[name + "::Y"][k] for k in keep]) for _, name in WHEELSETS]))
    return out
