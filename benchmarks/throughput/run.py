#!/usr/bin/env python3
"""Throughput benchmark: runs the FV and SPH throughput programs of the build (benchmarks/fv-throughput,
benchmarks/sph-throughput) with 1 and 2 threads and turns what they print into summary rows: FV cell
steps per second (one full second-order step of one cell; one and two phases; a fully wet 1000 x 1000
grid and a dam break where most cells are dry, counted per active cell) and SPH node steps per second
(one RK4 step of one node; 1e5 and 1e6 nodes; one and two phases), against the aims of issues 4 and 5.
Speed is measured here, never in a unit test. Writes OUT/throughput.txt (the programs' own output, with
the build flags) and OUT/summary.csv.

    run.py --build DIR --out DIR [--quick]     (--quick: small grids and node counts, for CI)
"""
import argparse, os, re, subprocess, sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import bench  # noqa: E402

NUM = r"([0-9.]+e[+-]?[0-9]+)"
AIM_FV = {1: 3e7, 2: 1.2e7}      # cell steps/s with 2 threads (issue 4), one and two phases
AIM_SPH = 1.2e6                  # RK4 node steps/s with 2 threads, one phase (issue 5)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=".")
    ap.add_argument("--out", default="out/throughput")
    ap.add_argument("--runout", default="", help="unused")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    fvp = os.path.join(a.build, "benchmarks", "fv-throughput", "fv_throughput")
    sphp = os.path.join(a.build, "benchmarks", "sph-throughput", "sph_throughput")
    log = []
    fv, sph = {}, {}
    for t in (1, 2):
        args = [fvp, "--threads", str(t)] + (["--n", "200", "--steps", "5"] if a.quick else [])
        out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
        log.append(out)
        for line in out.splitlines():
            m = re.search(NUM + r" cell[ -](?:updates|steps)/s", line)
            if m:
                fv[(line.split()[0], t)] = float(m.group(1))
        nodes = "10000" if a.quick else "100000,1000000"
        args = [sphp, "--threads", str(t), "--nodes", nodes, "--phases", "1,2"] + (["--steps", "3"] if a.quick else [])
        out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
        log.append(out)
        for line in out.splitlines():
            m = re.search(r"phases (\d) nodes +(\d+) threads (\d).*?" + NUM + r" node steps/s", line)
            if m:  # keyed by the requested size (a two-phase lattice rounds the node count)
                req = min((int(x) for x in nodes.split(",")), key=lambda r: abs(r - int(m.group(2))))
                sph[(int(m.group(1)), req, int(m.group(3)))] = float(m.group(4))
    with open(os.path.join(a.out, "throughput.txt"), "w") as f:
        f.write("\n".join(log))
    print("\n".join(log))
    rows = []
    names = sorted({k[0] for k in fv})
    for name in names:
        two = "2" in name.split("-")[-1] or "two" in name
        for t in (1, 2):
            if (name, t) not in fv:
                continue
            aim = AIM_FV[2 if two else 1] if t == 2 and not a.quick else None
            rows.append(bench.row("throughput", "%s_%dthread%s" % (name.replace("-", "_"), t, "s" if t > 1 else ""),
                                  "FV %s: cell steps/s, %d thread%s" % (name, t, "s" if t > 1 else ""),
                                  aim if aim else "-", fv[(name, t)], None,
                                  ">= aim" if aim else "", None if aim is None else fv[(name, t)] >= aim))
    for (ph, n, t), v in sorted(sph.items()):
        aim = AIM_SPH if (ph == 1 and t == 2 and not a.quick) else None
        rows.append(bench.row("throughput", "sph_%dph_%d_%dthread%s" % (ph, n, t, "s" if t > 1 else ""),
                              "SPH %d phase%s, about %d nodes: node steps/s, %d thread%s"
                              % (ph, "s" if ph > 1 else "", n, t, "s" if t > 1 else ""),
                              aim if aim else "-", None, v, ">= aim" if aim else "",
                              None if aim is None else v >= aim))
    return bench.write_summary(a.out, rows)


if __name__ == "__main__":
    sys.exit(main())
