#!/usr/bin/env python3
"""Consolidation benchmark: Terzaghi's layer (REFERENCES.md 3; docs/consolidation.md) through the C API of
src/common/consol.h, driven by consol_bench (built from consol_bench.c, found under --build), against the
exact Terzaghi series computed here, independently of the C code.

Layer: height h = 1 m, drained top, impermeable base, uniform initial excess u0 = 1e4 Pa, c_v = 0.01 m^2/s,
advanced as a propagation solver does it: one consol call per solver step dt = 0.1 s (T_v = c_v t / h^2
grows by 1e-3 per call). Methods: the single cosine mode started from p_b = u0 (as the solvers start a
uniform column) and from its Fourier amplitude (4/pi) u0; FD columns of nz points with FTCS and with CVODE
BDF + KLU at the case-file default tolerances (rtol 1e-6, atol 1e-3 Pa) and at tight ones (rtol 1e-8,
atol 1e-5 Pa). Errors are |u_b/u0 - exact| at the base; cost is wall time per column and call
(NCOL identical columns per call, one thread).

    run.py --runout PATH --build DIR --out DIR [--quick]

Writes OUT/consol_bench.csv (the program's output), OUT/consolidation.csv (errors and costs per method),
OUT/pressure.{png,pdf}, OUT/convergence.{png,pdf}, OUT/cost.{png,pdf}, OUT/summary.csv.
"""
import argparse, csv, io, math, os, subprocess, sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import bench  # noqa: E402

TV_CHECK = (0.1, 0.2, 0.5, 1.0)       # T_v where errors are stated
K_FD = 0.3                            # FD tolerance: max base error <= K_FD dzeta^2 (tests/test_consol.c)
ORDER_RANGE = (1.8, 2.2)              # observed order in nz of FTCS and of tight CVODE
NZ_REF = 21                           # the case-file default nz: the row quoted for errors and cost


def terzaghi_base(T, tol=1e-16):
    """Exact u/u0 at the impermeable base (z = H from the drained top): sum 2/M sin(M) e^{-M^2 T},
    M = pi (2m + 1) / 2, summed until a term is below tol."""
    if T <= 0:
        return 1.0
    s, m = 0.0, 0
    while True:
        M = math.pi * (2 * m + 1) / 2
        term = 2.0 / M * math.sin(M) * math.exp(-M * M * T)
        s += term
        if abs(term) < tol and m > 2:
            return s
        m += 1


def terzaghi_mean(T, tol=1e-16):
    """Exact depth mean of u/u0: sum 2/M^2 e^{-M^2 T} (1 - degree of consolidation)."""
    if T <= 0:
        return 1.0
    s, m = 0.0, 0
    while True:
        M = math.pi * (2 * m + 1) / 2
        term = 2.0 / (M * M) * math.exp(-M * M * T)
        s += term
        if term < tol and m > 2:
            return s
        m += 1


def program(build):
    for p in (os.path.join(build, "benchmarks", "consolidation", "consol_bench"),
              os.path.join(build, "consol_bench")):
        if os.access(p, os.X_OK):
            return p
    sys.exit("consolidation: consol_bench not found under %s (make benchmarks builds it)" % build)


def call(exe, args, env):
    r = subprocess.run([exe] + args, capture_output=True, text=True, env=env, check=True)
    return list(csv.DictReader(io.StringIO(r.stdout))), r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runout", default="", help="unused (the benchmark calls the C API directly)")
    ap.add_argument("--build", default=".")
    ap.add_argument("--out", default="out/consolidation")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    exe = program(os.path.abspath(a.build))
    env = dict(os.environ, OMP_NUM_THREADS="1")
    nzs = [11, 21, 41] if a.quick else [11, 21, 41, 81]
    ncol = 20 if a.quick else 50
    common = ["--nz", ",".join(map(str, nzs)), "--ncol", str(ncol), "--dt", "0.1", "--cv", "0.01", "--h", "1",
              "--u0", "1e4", "--tmax", "1.0", "--every", "10"]
    rec1, out1 = call(exe, common + ["--methods", "cosine,ftcs,cvode", "--rtol", "1e-6", "--atol", "1e-3"], env)
    rec2, out2 = call(exe, common + ["--methods", "cvode", "--rtol", "1e-8", "--atol", "1e-5"], env)
    for r in rec2:
        r["method"] = "cvode_tight"
    with open(os.path.join(a.out, "consol_bench.csv"), "w") as f:
        f.write(out1)
        f.write("".join(l.replace(",cvode,", ",cvode_tight,") + "\n" for l in out2.splitlines()[1:]))
    recs = rec1 + rec2

    # ---- series and errors
    series, cost = {}, {}
    for r in recs:
        key = (r["method"], int(r["nz"]))
        if r["record"] == "p":
            series.setdefault(key, []).append((float(r["T_v"]), float(r["base_over_u0"]), float(r["mean_over_u0"])))
        else:
            cost[key] = (float(r["us_per_column_call"]), float(r["wall_s"]), float(r["work_per_call"]))
    err = {}   # key -> {T_v: signed error of u_b/u0}
    for key, s in series.items():
        d = {}
        for T, b, m in s:
            for Tc in TV_CHECK:
                if abs(T - Tc) < 1e-9:
                    d[Tc] = b - terzaghi_base(Tc)
        err[key] = d
    emax = {k: max(abs(v) for v in d.values()) for k, d in err.items()}
    methods_fd = ("ftcs", "cvode", "cvode_tight")
    order = {m: bench.order([1.0 / (nz - 1) for nz in nzs], [emax[(m, nz)] for nz in nzs]) for m in methods_fd}
    with open(os.path.join(a.out, "consolidation.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "nz", "dzeta"] + ["err_base_Tv%g" % T for T in TV_CHECK] +
                   ["max_abs_err", "us_per_column_call", "work_per_call", "wall_s"])
        for key in sorted(err):
            m, nz = key
            c = cost.get(key, (float("nan"),) * 3)
            w.writerow([m, nz, "%.6g" % (1.0 / (nz - 1)) if nz > 1 else "-"] +
                       ["%.6e" % err[key][T] for T in TV_CHECK] + ["%.6e" % emax[key], "%.6g" % c[0], "%.6g" % c[2],
                                                                  "%.6g" % c[1]])

    # ---- summary rows (values in the fv column: the FV solver is the one that runs consolidation;
    #      SPH refuses it in this version, so the sph column is '-')
    B = "consolidation"
    rows = []
    for T in TV_CHECK:
        t = ("%g" % T).replace(".", "")
        ex = terzaghi_base(T)
        rows.append(bench.row(B, "exact_T%s" % t, "Terzaghi: base u/u0 at T_v = %g (series)" % T, ex, None, None, "", None))
        cf = ex + err[("cosine_fourier", 1)][T]
        closed = 4 / math.pi * math.exp(-math.pi ** 2 * T / 4)
        rows.append(bench.row(B, "cosf_T%s" % t, "single mode from (4/pi) u0: base u/u0 at T_v = %g" % T, ex, cf, None,
                              "= (4/pi) e^(-pi^2 T_v/4) within 1e-9", abs(cf - closed) < 1e-9))
        cu = ex + err[("cosine_u0", 1)][T]
        rows.append(bench.row(B, "cosu0_T%s" % t, "single mode from p_b = u0: base u/u0 at T_v = %g" % T, ex, cu, None,
                              "", None))
        for m, lab in (("ftcs", "FTCS"), ("cvode", "CVODE")):
            rows.append(bench.row(B, "%s_T%s" % (m, t), "FD %s nz = %d: base error |u_b/u0 - exact| at T_v = %g"
                                  % (lab, NZ_REF, T), 0.0, abs(err[(m, NZ_REF)][T]), None, "", None))
    for m, lab in (("ftcs", "FTCS"), ("cvode", "CVODE rtol 1e-6"), ("cvode_tight", "CVODE rtol 1e-8")):
        for nz in nzs:
            tol = K_FD / (nz - 1) ** 2
            rows.append(bench.row(B, "%s_err_nz%d" % (m, nz), "FD %s nz = %d: max base error over T_v = 0.1..1 (u0)"
                                  % (lab, nz), 0.0, emax[(m, nz)], None, "<= %g dz^2 = %.2g" % (K_FD, tol) if m != "cvode" else "",
                                  emax[(m, nz)] <= tol if m != "cvode" else None))
        strict = m != "cvode"
        rows.append(bench.row(B, "%s_order" % m, "FD %s: observed order in nz of the max base error" % lab, 2.0,
                              order[m], None, "in [%g, %g]" % ORDER_RANGE if strict else "",
                              (ORDER_RANGE[0] <= order[m] <= ORDER_RANGE[1]) if strict else None))
    rows.append(bench.row(B, "cos_cost", "single mode: wall time per column and call (us)", None,
                          cost[("cosine_u0", 1)][0], None, "", None))
    for nz in nzs:
        cf_, cc_ = cost[("ftcs", nz)][0], cost[("cvode", nz)][0]
        rows.append(bench.row(B, "ftcs_cost_nz%d" % nz, "FTCS nz = %d: wall time per column and call (us)" % nz,
                              None, cf_, None, "", None))
        rows.append(bench.row(B, "cvode_cost_nz%d" % nz, "CVODE nz = %d: wall time per column and call (us)" % nz,
                              None, cc_, None, "", None))
        rows.append(bench.row(B, "ratio_nz%d" % nz, "cost ratio CVODE / FTCS at nz = %d (dt = 0.1 s calls)" % nz,
                              None, cc_ / cf_, None, "", None))

    # ---- figures
    plt = bench.figure_backend()
    Tf = np.linspace(0.005, 1.0, 400)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    ax[0].plot(Tf, [terzaghi_base(T) for T in Tf], "k-", lw=2.5, alpha=0.35, label="Terzaghi series (exact)")
    style = {"cosine_u0": ("C3", "--", "single mode, p_b(0) = u0"),
             "cosine_fourier": ("C1", "-.", "single mode, p_b(0) = (4/pi) u0"),
             "ftcs": ("C0", "-", "FD FTCS"), "cvode": ("C2", ":", "FD CVODE rtol 1e-6"),
             "cvode_tight": ("C4", "-", "FD CVODE rtol 1e-8")}
    for key in sorted(series):
        m, nz = key
        if m.startswith("cvode") and nz != nzs[0] or m == "ftcs" and nz != nzs[0]:
            pass
        T, b, _ = map(np.array, zip(*series[key]))
        col, ls, lab = style[m]
        lab = lab + ("" if nz == 1 else " nz = %d" % nz)
        if nz in (1, nzs[0]):
            ax[0].plot(T, b, color=col, ls=ls, lw=1.2, label=lab)
        e = np.abs(b[T > 0] - np.array([terzaghi_base(t) for t in T[T > 0]]))
        if nz in (1, NZ_REF):
            ax[1].semilogy(T[T > 0], np.maximum(e, 1e-12), color=col, ls=ls, lw=1.2, label=lab)
    ax[0].set_xlabel("time factor T_v = c_v t / h^2"); ax[0].set_ylabel("basal excess pore pressure u_b / u0")
    ax[0].legend(fontsize=8); ax[0].grid(alpha=0.3)
    ax[1].set_xlabel("time factor T_v"); ax[1].set_ylabel("|u_b / u0 - Terzaghi|")
    ax[1].legend(fontsize=8); ax[1].grid(alpha=0.3, which="both")
    fig.suptitle("Terzaghi layer (drained top, impermeable base, uniform u0), one consol call per dt = 0.1 s")
    bench.save(fig, a.out, "pressure")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    dz = np.array([1.0 / (nz - 1) for nz in nzs])
    for m in methods_fd:
        col, ls, lab = style[m]
        ax.loglog(dz, [emax[(m, nz)] for nz in nzs], "o", color=col, ls=ls,
                  label="%s (order %.2f)" % (lab, order[m]))
    ax.loglog(dz, K_FD * dz ** 2, "k:", lw=1, label="tolerance %g dzeta^2" % K_FD)
    for m in ("cosine_u0", "cosine_fourier"):
        ax.axhline(emax[(m, 1)], color=style[m][0], ls=style[m][1], lw=1, label=style[m][2])
    ax.set_xlabel("dzeta = 1 / (nz - 1)"); ax.set_ylabel("max |u_b/u0 - exact| over T_v = 0.1, 0.2, 0.5, 1")
    ax.legend(fontsize=7); ax.grid(alpha=0.3, which="both")
    ax.set_title("Error against column resolution")
    bench.save(fig, a.out, "convergence")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    for m in methods_fd + ("cosine_u0", "cosine_fourier"):
        ks = [k for k in sorted(cost) if k[0] == m]
        col, ls, lab = style[m]
        ax.loglog([cost[k][0] for k in ks], [emax[k] for k in ks], "o", color=col, ls=ls, label=lab)
        for k in ks:
            if k[1] > 1:
                ax.annotate("%d" % k[1], (cost[k][0], emax[k]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("wall time per column and call (us, one thread)")
    ax.set_ylabel("max |u_b/u0 - exact| over T_v = 0.1..1")
    ax.set_title("Error against cost (labels: nz)")
    ax.legend(fontsize=7); ax.grid(alpha=0.3, which="both")
    bench.save(fig, a.out, "cost")
    plt.close(fig)
    return bench.write_summary(a.out, rows)


if __name__ == "__main__":
    sys.exit(main())
