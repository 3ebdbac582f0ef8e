"""What holds the step in the PRPS drop's steady descent, and whether step-size control or another
explicit 5(4) pair would take fewer evaluations (issue item 6: 1,000 drops of
examples/prps_dispersion.yaml).

    python benchmarks/step_control.py            # about 10 s after the kernels are compiled
    python benchmarks/step_control.py --json     # the same figures as one JSON object

The drop model of the example (models/prps/flat_circular_drop.yaml, filled canopy) is integrated
over two 10 s segments of its steady descent (from t = 50 s and t = 120 s of a dopri5 run at
rtol = atol = 1e-6), by explicit Runge-Kutta pairs written out in Python here on `model.xdot`, at
rtol = atol = 1e-6 and max_step 0.05 s as the example: the pair of kanemb's dopri5 (Dormand and
Prince 1980) and Tsitouras' 5(4) pair (Ch. Tsitouras, "Runge-Kutta pairs of order 5(4) satisfying
only the first column simplifying assumption", Computers & Mathematics with Applications 62 (2011)
770-775), each under four step-size controllers: the integral one (safety 0.9, growth <= 10x), the
proportional-integral one of Hairer, Norsett and Wanner's DOPRI5 with beta = 0.04 (kanemb's) and
0.08, and Soderlind's digital filter H211b (b = 4) ("Digital filters in adaptive
time-stepping", ACM TOMS 29 (2003) 1-26). Per case: accepted and rejected steps, evaluations, and
the largest error at the segment end against a reference run (dopri5, tolerance 1e-11, steps
<= 0.01 s) in units of the tolerance's scale atol + rtol |x|.

It also splits the error estimate of one dopri5 step from t = 50 s by state component, for steps of
0.03-0.05 s: which component's error the step size answers to.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import prps_study  # noqa: E402  (beside this file)

TOL = 1e-6
MAX_STEP = 0.05
SEGMENT_S = 10.0
STARTS_S = (50.0, 120.0)


def _dopri5():
    """kanemb's dopri5 pair, from the constants its integrator is compiled with: c, a (rows; the
    last is b, FSAL) and e = b - b^ (the error weights)."""
    from kanemb.simulate import integrators as I

    return {
        "c": (0.0, I.C2, I.C3, I.C4, I.C5, 1.0, 1.0),
        "a": (
            (),
            (I.A21,),
            (I.A31, I.A32),
            (I.A41, I.A42, I.A43),
            (I.A51, I.A52, I.A53, I.A54),
            (I.A61, I.A62, I.A63, I.A64, I.A65),
            (I.A71, 0.0, I.A73, I.A74, I.A75, I.A76),
        ),
        "e": (I.E1, 0.0, I.E3, I.E4, I.E5, I.E6, I.E7),
    }


def _tsitouras():
    """Tsitouras (2011), table of the 5(4) pair: the first entry of each row of a is c_i minus the
    rest of the row (the row-sum condition)."""
    c = (0.0, 0.161, 0.327, 0.9, 0.9800255409045097, 1.0, 1.0)
    rest = (
        (),
        (),
        (0.3354806554923570,),
        (-6.359448489975075, 4.362295432869581),
        (-11.74888356406283, 7.495539342889836, -0.09249506636175525),
        (-12.92096931784711, 8.159367898576159, -0.071584973281401, -0.02826905039406838),
    )
    a = [()] + [(c[i] - sum(rest[i]),) + rest[i] for i in range(1, 6)]
    b = (
        0.09646076681806523,
        0.01,
        0.4798896504144996,
        1.379008574103742,
        -3.290069515436081,
        2.324710524099774,
    )
    a.append(b)
    e = (
        0.001780011052226,
        0.000816434459657,
        -0.007880878010262,
        0.144711007173263,
        -0.582357165452555,
        0.458082105929187,
        -1 / 66,
    )
    return {"c": c, "a": tuple(a), "e": e}


DOPRI5 = _dopri5()
TSIT5 = _tsitouras()
PAIRS = {"dopri5": DOPRI5, "tsit5": TSIT5}


def integral(err, e1, h, h1):
    return min(10.0, max(0.2, 0.9 * err**-0.2))


def pi_controller(beta):
    expo = 0.2 - 0.75 * beta
    return lambda err, e1, h, h1: min(5.0, max(0.2, 0.9 * err**-expo * e1**beta))


def h211b(b=4.0, k=5.0):
    return lambda err, e1, h, h1: min(
        5.0, max(0.2, (0.9 / err) ** (1 / (b * k)) * (0.9 / e1) ** (1 / (b * k)) * (h / h1) ** (-1 / b))
    )


CONTROLLERS = {
    "integral": integral,
    "PI beta 0.04 (kanemb)": pi_controller(0.04),
    "PI beta 0.08": pi_controller(0.08),
    "H211b b=4": h211b(4.0),
}


def integrate(f, pair, t0, x0, t1, tol, control, hmax=MAX_STEP):
    """(x at t1, accepted, rejected) of the explicit pair with the controller control(err, previous
    accepted err, h, previous accepted h) -> factor; no growth on the step after a rejection."""
    c, a, e = pair["c"], pair["a"], pair["e"]
    t, x, h = t0, x0.copy(), 0.01
    k1 = f(t, x)
    acc = rej = 0
    e1, h1, rejected = 1e-4, h, False
    while t < t1 - 1e-12:
        hh = min(h, t1 - t)
        ks = [k1]
        for s in range(1, 7):
            ks.append(f(t + c[s] * hh, x + hh * sum(w * k for w, k in zip(a[s], ks, strict=False))))
        xn = x + hh * sum(w * k for w, k in zip(a[6], ks, strict=False))
        est = hh * sum(w * k for w, k in zip(e, ks, strict=True))
        err = max(math.sqrt(np.mean((est / (tol + tol * np.maximum(abs(x), abs(xn)))) ** 2)), 1e-10)
        if err <= 1.0:
            h_new = hh * control(err, e1, hh, h1)
            if rejected:
                h_new = min(h_new, hh)
            e1, h1, rejected = max(err, 1e-4), hh, False
            t, x, k1, h = t + hh, xn, ks[6], min(hmax, h_new)
            acc += 1
        else:
            rej += 1
            rejected = True
            h = hh * max(0.2, 0.9 * err**-0.2)
    return x, acc, rej


def error_split(f, t, x, names, hs=(0.03, 0.037, 0.045, 0.05)):
    """Per step size: dopri5's error norm of one step from (t, x) and the components carrying it."""
    c, a, e = DOPRI5["c"], DOPRI5["a"], DOPRI5["e"]
    rows = []
    for h in hs:
        ks = [f(t, x)]
        for s in range(1, 7):
            ks.append(f(t + c[s] * h, x + h * sum(w * k for w, k in zip(a[s], ks, strict=False))))
        xn = x + h * sum(w * k for w, k in zip(a[6], ks, strict=False))
        r = h * sum(w * k for w, k in zip(e, ks, strict=True)) / (TOL + TOL * np.maximum(abs(x), abs(xn)))
        share = r**2 / float(np.sum(r**2))
        top = np.argsort(-share)[:3]
        rows.append(
            {
                "h_s": h,
                "error_norm": float(math.sqrt(np.mean(r**2))),
                "largest_shares": {names[i]: round(float(share[i]), 3) for i in top},
            }
        )
    return rows


def state_names(m):
    names = []
    for kind, sl in (("q", m.q_slice), ("u", m.u_slice)):
        for jn in m.joint_names:
            s = sl(jn)
            names += [f"{kind}:{jn}[{i}]" for i in range(s.stop - s.start)]
    return names


def measure():
    import kanemb

    base = kanemb.load_model(os.path.join(prps_study.ROOT, "models", "prps", "flat_circular_drop.yaml"))
    res = base.simulate(rtol=TOL, atol=TOL, max_step=MAX_STEP)
    segments = []
    for t_s in STARTS_S:
        m, t0, x0 = prps_study.steady_descent_state(res, t_s)
        D = m.make_data()

        def f(t, x, m=m, D=D):
            return np.array(m.xdot(t, x, D))

        ref, _, _ = integrate(f, DOPRI5, t0, x0, t0 + SEGMENT_S, 1e-11, integral, hmax=0.01)
        segments.append((f, t0, x0, ref, m))
    out = {
        "tolerance": TOL,
        "max_step_s": MAX_STEP,
        "segments_s": [[t0, t0 + SEGMENT_S] for _, t0, *_ in segments],
    }
    cases = []
    for pname, pair in PAIRS.items():
        for cname, control in CONTROLLERS.items():
            acc = rej = 0
            errs = []
            for f, t0, x0, ref, _m in segments:
                xe, a_, r_ = integrate(f, pair, t0, x0, t0 + SEGMENT_S, TOL, control)
                acc, rej = acc + a_, rej + r_
                errs.append(float(np.max(np.abs(xe - ref) / (TOL + TOL * np.abs(ref)))))
            cases.append(
                {
                    "pair": pname,
                    "controller": cname,
                    "accepted": acc,
                    "rejected": rej,
                    "evaluations": 6 * (acc + rej),
                    "end_error_in_tolerance_scale": [round(v, 2) for v in errs],
                }
            )
    out["cases"] = cases
    f, t0, x0, _ref, m = segments[0]
    out["error_split_at_t_s"] = t0
    out["error_split"] = error_split(f, t0, x0, state_names(m))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = ap.parse_args(argv)
    out = measure()
    if args.json:
        print(json.dumps(out, indent=1))
        return
    print(f"steady descent, {len(out['segments_s'])} segments of {SEGMENT_S:g} s, rtol = atol = {TOL:g}")
    for c in out["cases"]:
        print(
            f"  {c['pair']:7s} {c['controller']:22s} accepted {c['accepted']:4d}  rejected {c['rejected']:3d}"
            f"  evaluations {c['evaluations']:5d}  end error / tolerance {c['end_error_in_tolerance_scale']}"
        )
    print(f"dopri5 error estimate of one step from t = {out['error_split_at_t_s']:.2f} s:")
    for r in out["error_split"]:
        print(f"  h = {r['h_s']:.3f} s  norm {r['error_norm']:7.3f}  shares {r['largest_shares']}")


if __name__ == "__main__":
    main()
