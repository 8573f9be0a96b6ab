#!/usr/bin/env python3
"""run_all.py -- `make benchmarks` / `make benchmarks-quick`: runs every benchmark's run.py in turn
(BENCHMARKS below), each into OUT/NAME, then prints the summary table of all of them with the wall time
of each, writes OUT/summary.csv and, for the paper, OUT/summary.tex (the table) and OUT/numbers.tex
(every number of every row as \\rn{BENCH/KEY/fv|sph|ref}).

Exit status: 1 if a benchmark did not complete (its run.py failed or wrote no summary); with --quick
(the regression set of CI) also 1 if a summary row FAILs. The full set reports FAIL rows in the table
(a field analogue that does not reproduce an observation is a result, not a broken build) and exits 0.

    run_all.py --runout PATH --build DIR --out DIR [--quick] [--only NAME,...]
"""
import argparse, csv, os, subprocess, sys, time

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)
import bench  # noqa: E402

# name, in the quick set?
BENCHMARKS = [("verification", True), ("incline", True), ("channel", True), ("consolidation", True), ("seed000", True),
              ("aberfan", False), ("johnsons-landing", False), ("throughput", True)]


def tex_escape(s):
    for a, b in (("\\", "\\textbackslash{}"), ("&", "\\&"), ("%", "\\%"), ("_", "\\_"), ("#", "\\#"),
                 ("^", "\\^{}"), ("~", "$\\sim$")):
        s = s.replace(a, b)
    return s


def write_tex(out, rows):
    with open(os.path.join(out, "numbers.tex"), "w") as f:
        f.write("% written by benchmarks/run_all.py -- do not edit\n")
        for r in rows:
            for col, tag in (("fv", "fv"), ("sph", "sph"), ("reference", "ref")):
                f.write("\\expandafter\\def\\csname rn@%s/%s/%s\\endcsname{%s}\n"
                        % (r["benchmark"], r["key"], tag, tex_escape(r[col])))
    with open(os.path.join(out, "summary.tex"), "w") as f:
        f.write("% written by benchmarks/run_all.py -- do not edit\n")
        f.write("\\begin{longtable}{p{2.2cm}p{5.2cm}p{1.9cm}p{1.5cm}p{1.5cm}p{1.6cm}l}\n\\toprule\n"
                "benchmark & metric & reference & FV & SPH & tolerance & \\\\\n\\midrule\n\\endhead\n")
        for r in rows:
            f.write(" & ".join(tex_escape(r[c]) for c in ("benchmark", "metric", "reference", "fv", "sph",
                                                         "tolerance", "pass")) + " \\\\\n")
        f.write("\\bottomrule\n\\end{longtable}\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runout", required=True)
    ap.add_argument("--build", default=".", help="build directory (benchmark programs)")
    ap.add_argument("--out", default="benchmarks-out")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", default="", help="comma-separated benchmark names")
    a = ap.parse_args()
    only = [x for x in a.only.split(",") if x]
    runout = os.path.abspath(a.runout)
    rows, times, failed = [], [], []
    t_all = time.time()
    for name, quick in BENCHMARKS:
        if (a.quick and not quick) or (only and name not in only):
            continue
        if not os.path.exists(os.path.join(here, name, "run.py")):
            print("==> %s: no run.py, skipped" % name)
            continue
        out = os.path.join(a.out, name)
        os.makedirs(out, exist_ok=True)
        cmd = [sys.executable, os.path.join(here, name, "run.py"), "--runout", runout, "--out", out,
               "--build", os.path.abspath(a.build)] + (["--quick"] if a.quick else [])
        print("==> %s" % name, flush=True)
        t0 = time.time()
        summ = os.path.join(out, "summary.csv")
        if os.path.exists(summ):
            os.remove(summ)  # a stale summary must not stand in for a failed run
        rc = subprocess.run(cmd).returncode
        times.append((name, time.time() - t0))
        try:
            with open(summ, newline="") as f:
                rows += list(csv.DictReader(f))
        except OSError:
            rc = rc or 1
        if rc != 0:
            failed.append(name)
    total = time.time() - t_all
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=bench.SUMMARY_FIELDS)
        w.writeheader()
        w.writerows(rows)
    write_tex(a.out, rows)
    print("\n==> summary (%s)" % ("quick set" if a.quick else "all benchmarks"))
    bench.print_table(rows)
    print("\nwall time: " + ", ".join("%s %.0f s" % t for t in times) + "; total %.0f s (%.1f min)"
          % (total, total / 60))
    nfail = sum(r["pass"] == "FAIL" for r in rows)
    npass = sum(r["pass"] == "pass" for r in rows)
    print("rows: %d pass, %d FAIL, %d informative" % (npass, nfail, len(rows) - npass - nfail))
    if failed:
        print("did not complete: " + ", ".join(failed))
        return 1
    return 1 if (a.quick and nfail) else 0


if __name__ == "__main__":
    sys.exit(main())
