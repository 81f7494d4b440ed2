"""DYTSI input files for the dycurv/DYTSI comparison (benches/dytsi/compare.sh).

The car block carries the Cooperrider car's parameters as DYTSI's shipped examples give
them (the same values models/cooperrider-dytsi.ron transcribes from MODEL.md). Each case
is written as its own XML file; DYTSI is run on each from a folder holding its
RSGEO/1o40/RSGEO.dat.
"""
import sys

CAR = """      <CooperriderOrthogonalModel>
        <RSGEO_Path Interp="cspline">RSGEO/1o40/RSGEO.dat</RSGEO_Path>
        <r0>0.425</r0><h1>0.0762</h1><h2>1.5584</h2><a>0.75</a>
        <l1>0.30</l1><l2>0.30</l2><l3>0.30</l3>
        <v1>0.6488</v1><v2>0.30</v2><v3>0.30</v3><v4>0.3096</v4>
        <u1>7.5</u1><u2>1.074</u2><x1>0.349</x1>
        <s1>0.62</s1><s2>0.6584</s2><s3>0.68</s3><s4>0.759</s4>
        <k1>1823000.0</k1><k2>3646000.0</k2><k3>3646000.0</k3>
        <k4>182300.0</k4><k5>333300.0</k5><k6>903350.0</k6>
        <D1>20000.0</D1><D2>29200.0</D2><D3>0.0</D3><D4>0.0</D4><D5>0.0</D5>
        <D6>166669.0</D6>
      </CooperriderOrthogonalModel>"""


def body(tag, values, ws=False):
    names = ["Y", "YDOT", "Z", "ZDOT", "PHI", "PHIDOT", "PSI", "PSIDOT"]
    names += ["BETA"] if ws else ["CHI", "CHIDOT"]
    return "<%s>%s</%s>" % (
        tag, "".join("<%s>%r</%s>" % (n, float(values.get(n, 0.0)), n) for n in names), tag)


def starting(kind, ll_y=0.0, tl_y=0.0, all_wheelsets=False):
    """Starting values: the car centred, LL displaced `ll_y` and TL `tl_y` (m), or with
    `all_wheelsets` every wheelset displaced `ll_y`."""
    lt_y = tt_y = ll_y if all_wheelsets else 0.0
    if all_wheelsets:
        tl_y = ll_y
    attr = ' type="%s"' % kind if kind else ""
    return ("<StartingValues%s><CarBody>%s<LeadingBogieFrame>%s"
            "<LeadingWheelSet>%s</LeadingWheelSet><TrailingWheelSet>%s</TrailingWheelSet>"
            "</LeadingBogieFrame><TrailingBogieFrame>%s"
            "<LeadingWheelSet>%s</LeadingWheelSet><TrailingWheelSet>%s</TrailingWheelSet>"
            "</TrailingBogieFrame></CarBody></StartingValues>") % (
        attr, body("CarBodyValues", {}), body("LeadingBogieFrameValues", {}),
        body("LLWheelSetValues", {"Y": ll_y}, True), body("LTWheelSetValues", {"Y": lt_y}, True),
        body("TrailingBogieFrameValues", {}),
        body("TLWheelSetValues", {"Y": tl_y}, True), body("TTWheelSetValues", {"Y": tt_y}, True))


def solver(name, abs_tol, rel_tol, store, jac):
    return ("<Solver Name=\"%s\"><AbsPrecision>%g</AbsPrecision><RelPrecision>%g</RelPrecision>"
            "<InitStepLength>1e-6</InitStepLength><StoreFrequency>%g</StoreFrequency>"
            "<JacStoreFrequency>%g</JacStoreFrequency></Solver>"
            "<Output><Format>TAB</Format><Plotting>GNUPlot</Plotting></Output>") % (
        name, abs_tol, rel_tol, store, jac)


def document(tests):
    return ('<?xml version="1.0" encoding="ISO-8859-1"?>\n<input OutputFolder="./Output">\n'
            + "\n".join(tests) + "\n</input>\n")


def transient(name, speed, t_end, ll_y, tl_y, slv, radius=1e99, cant=0.0, ramp=None):
    curve = ""
    if ramp is not None:
        curve = ("<TransientRadius type=\"lin\"><StartValue>1e99</StartValue><EndValue>%r</EndValue>"
                 "<TransientTime>%r</TransientTime></TransientRadius>"
                 "<TransientPhi_se type=\"lin\"><StartValue>0.0</StartValue><EndValue>%r</EndValue>"
                 "<TransientTime>%r</TransientTime></TransientPhi_se>") % (radius, ramp, cant, ramp)
    return ("<Transient TestName=\"%s\">%s<Model>\n%s\n</Model>"
            "<TSpan><StartValue>0.0</StartValue><EndValue>%r</EndValue></TSpan>"
            "<Speed>%r</Speed><Radius>%r</Radius><Phi_se>%r</Phi_se>%s%s</Transient>") % (
        name, slv, CAR, t_end, speed, radius, cant, curve, starting(None, ll_y, tl_y))


def bifurcation(name, v0, v1, dv, dwell, kind, ll_y, tl_y, slv, all_wheelsets=False):
    return ("<Bifurcation TestName=\"%s\">%s<Model>\n%s\n</Model>"
            "<TSpan><StartValue>0.0</StartValue><EndValue>%r</EndValue></TSpan>"
            "<SpeedRange><StartValue>%r</StartValue><EndValue>%r</EndValue><StepSize>%r</StepSize></SpeedRange>"
            "<RadiusRange><StartValue>1e99</StartValue><EndValue>1e99</EndValue></RadiusRange>"
            "<Phi_seRange><StartValue>0.0</StartValue><EndValue>0.0</EndValue></Phi_seRange>"
            "%s</Bifurcation>") % (name, slv, CAR, dwell, v0, v1, dv,
                                     starting(kind, ll_y, tl_y, all_wheelsets))


# The cases (see benches/dytsi/README.md for why each is set as it is).
CANT_1600 = 0.073399221302151


def cases():
    bdf = solver("bdf", 1e-8, 1e-6, 0.01, -1.0)
    return {
        # The shipped transient: 40 m/s, 10 s, LL 0.1 mm, TL 8 mm, sdirkNT1 abs 1e-8.
        "transient": document([transient("transient", 40.0, 10.0, 1e-4, 8e-3,
                                          solver("sdirkNT1", 1e-8, 1e-6, 0.01, -1.0))]),
        # The same transient with the BDF solver at tight tolerances: DYTSI's reference for
        # the accuracy of its shipped (sdirkNT1, abs 1e-8) run.
        "transient-ref": document([transient("transient-ref", 40.0, 10.0, 1e-4, 8e-3,
                                              solver("bdf", 1e-10, 1e-8, 0.01, -1.0))]),
        # Jacobians at the centred state, 100..112 m/s every 0.5 m/s (around the hunting
        # crossing): one step of 1e-6 s from rest, then a dump.
        "linear": document([bifurcation("linear", 100.0, 112.0, 0.5, 2e-6, "all", 0.0, 0.0,
                                        solver("bdf", 1e-8, 1e-6, 1e-6, 1e-6))]),
        # Continuation down: a limit cycle built at 130 m/s (above the linear critical
        # speed) from every wheelset displaced 5 mm (as dycurv's down branch starts), then
        # 10 s per 1 m/s step down to 20 m/s, each from the last state.
        "down": document([bifurcation("down", 130.0, 20.0, -1.0, 10.0, "first", 5e-3, 5e-3, bdf,
                                      all_wheelsets=True)]),
        # The first 16 speeds of the continuation down (130 to 115 m/s), for the corrected
        # DYTSI build's like-with-like limit cycles.
        "down-short": document([bifurcation("down-short", 130.0, 115.0, -1.0, 10.0, "first", 5e-3,
                                            5e-3, bdf, all_wheelsets=True)]),
        # The shipped straight sweep: 20..160 m/s, step 1, 10 s each, every speed from LL 0.1 mm.
        "up": document([bifurcation("up", 20.0, 160.0, 1.0, 10.0, "all", 1e-4, 0.0, bdf)]),
        # Every tenth speed of that sweep (20, 30, ..., 160 m/s): its speeds are independent
        # runs, so their CPU time times 141/15 estimates the whole sweep's.
        "up-sample": document([bifurcation("up-sample", 20.0, 160.0, 10.0, 10.0, "all", 1e-4, 0.0, bdf)]),
        # The 1600 m curve with 110 mm cant at four speeds: a 20 s entry ramp, then 10 s held.
        "curve": document([transient("curve-%d" % v, float(v), 30.0, 0.0, 0.0, bdf,
                                     1600.0, CANT_1600, 20.0) for v in (10, 20, 30, 40)]),
    }


if __name__ == "__main__":
    out = sys.argv[1]
    for name, text in cases().items():
        with open("%s/%s.xml" % (out, name), "w") as f:
            f.write(text)
