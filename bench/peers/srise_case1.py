#!/usr/bin/env python3
"""The consistent Case 1 closed loop (SRISE, or RISE), written plainly in Python: a peer for
hyservo's speed, not part of it. Same model and discretisation as hyservo: linear plant (1)-(3),
controller sampled every T_s with explicit Euler in tanh coordinates, zero-order hold, actuator
limit, plant by classical RK4 with n substeps per period -- a plain loop over Python floats (the
way the paper's users write such a script; solve_ivp restarted every 0.2 ms period would be
slower still).

    srise_case1.py SUMMARY_JSON [srise|rise]

SUMMARY_JSON is results/consistent-case1/summary.json from `hyservo run`: the parameters and
gains as run are read from it, and the max |z1| it reports is compared with this script's.
"""
import json
import math
import sys
import time


def main(path, controller="srise"):
    s = json.load(open(path))
    p = s["parameters"]["true"]
    th = s["parameters"]["theta_nominal"]
    t1, t2, t3 = th["theta1_V_s3_per_m"], th["theta2_V_s_per_m"], th["theta3_V_s2_per_m"]
    c = s["controllers"][controller]
    g = c["gains"]
    T = s["simulation"]["period_s"]
    horizon = s["simulation"]["horizon_s"]
    usat = s["simulation"]["u_sat_V"]
    n = c["substeps"]
    m, B, A = p["mass_kg"], p["viscous_friction_N_s_per_m"], p["area_m2"]
    Vt, be, kg, kt = p["total_volume_m3"], p["bulk_modulus_Pa"], p["flow_gain_m3_per_s_V"], p["leakage_m5_per_N_s"]
    pg = 4.0 * be / Vt
    h = T / n
    w = math.pi  # Case 1: x1d = 0.02 sin(pi t)(1 - exp(-0.01 t^2)); f = 1000 sin(pi(t-10)) on [10, 12]

    def ref(t):
        a, cc = 0.020, 0.01
        s0, c0 = math.sin(w * t), math.cos(w * t)
        s1, s2, s3 = w * c0, -w * w * s0, -w ** 3 * c0
        e = math.exp(-cc * t * t)
        g0, g1 = 1 - e, 2 * cc * t * e
        g2, g3 = (2 * cc - 4 * cc * cc * t * t) * e, (-12 * cc * cc * t + 8 * cc ** 3 * t ** 3) * e
        return (a * s0 * g0, a * (s1 * g0 + s0 * g1), a * (s2 * g0 + 2 * s1 * g1 + s0 * g2),
                a * (s3 * g0 + 3 * s2 * g1 + 3 * s1 * g2 + s0 * g3))

    def force(t):
        return 1000.0 * math.sin(w * (t - 10.0)) if 10.0 <= t <= 12.0 else 0.0

    def deriv(y, v, pl, u, f):
        return v, (pl * A - B * v - f) / m, pg * (kg * u - A * v - kt * pl)

    y = v = pl = 0.0
    q = ww = integral = 0.0
    z3_0 = None
    max_e = 0.0
    N = round(horizon / T)
    start = time.perf_counter()
    for k in range(N + 1):
        t = k * T
        xd, vd, ad, jd = ref(t)
        f = force(t)
        x3 = (pl * A - B * v - f) / m
        z1, dz1, ddz1 = y - xd, v - vd, x3 - ad
        z2 = dz1 + g["k1"] * z1
        dz2 = ddz1 + g["k1"] * dz1
        ua = t1 * jd + t2 * vd + t3 * ad
        if controller == "srise":
            z3 = dz2 + g["k2"] * z2 + q
            u = ua + g["gamma1"] * ww
            sg = (z3 > 0) - (z3 < 0)
            q += T * (-g["gamma1"] * g["kr1"] * z3 - g["kr2"] * q)
            ww += T * (-g["kr1"] * g["k3"] * z3 - g["beta"] * sg)
            q, ww = max(-1.0, min(1.0, q)), max(-1.0, min(1.0, ww))
        else:
            z3 = dz2 + g["k2"] * z2
            if z3_0 is None:
                z3_0 = z3
            u = ua - g["kr1"] * (z3 - z3_0) - integral
            sg = (z3 > 0) - (z3 < 0)
            integral += T * (g["kr1"] * g["k3"] * z3 + g["beta"] * sg)
        max_e = max(max_e, abs(z1))
        if k == N:
            break
        u = max(-usat, min(usat, u))
        for st in range(n):
            ts = t + st * h
            f0, fm, f1 = force(ts), force(ts + 0.5 * h), force(ts + h)
            a1 = deriv(y, v, pl, u, f0)
            a2 = deriv(y + 0.5 * h * a1[0], v + 0.5 * h * a1[1], pl + 0.5 * h * a1[2], u, fm)
            a3 = deriv(y + 0.5 * h * a2[0], v + 0.5 * h * a2[1], pl + 0.5 * h * a2[2], u, fm)
            a4 = deriv(y + h * a3[0], v + h * a3[1], pl + h * a3[2], u, f1)
            y += h / 6 * (a1[0] + 2 * a2[0] + 2 * a3[0] + a4[0])
            v += h / 6 * (a1[1] + 2 * a2[1] + 2 * a3[1] + a4[1])
            pl += h / 6 * (a1[2] + 2 * a2[2] + 2 * a3[2] + a4[2])
    wall = time.perf_counter() - start
    ours = c["max_abs_error_m"]
    print("python %s: max|z1| = %.9e m (hyservo %.9e, relative difference %.2e); %.3f s wall"
          % (controller, max_e, ours, abs(max_e - ours) / ours, wall))


if __name__ == "__main__":
    main(*sys.argv[1:])
