#!/usr/bin/env python3
"""mkinputs.py -- `make paper`: the LaTeX inputs that come from the benchmark output.

    mkinputs.py --bench BENCH_OUT --out DIR

Reads BENCH_OUT/summary.csv (written by benchmarks/run_all.py) and the figures BENCH_OUT/NAME/*.pdf|png,
and writes
  DIR/table-NAME.tex   one table per benchmark: its checks (the summary rows with a pass/fail verdict; all its
                       rows when it has none), every number as \\rn{NAME/KEY/COL}
                       (so the values themselves come from BENCH_OUT/numbers.tex, never from here);
  DIR/generated.tex    \\rnbenchmark{NAME} for every benchmark with rows, \\rnfigfile{NAME/STEM}{EXT} for every
                       figure on disk (the paper's appendix shows those the text does not cite).
Nothing here types a number: it only copies names and texts of the summary rows.
"""
import argparse, csv, os, re, sys


def tex_escape(s):
    out = []
    for ch in s:
        out.append({"\\": "\\textbackslash{}", "&": "\\&", "%": "\\%", "_": "\\_", "#": "\\#",
                    "^": "\\^{}", "~": "$\\sim$", "$": "\\$", "{": "\\{", "}": "\\}",
                    "<": "$<$", ">": "$>$"}.get(ch, ch))
    return "".join(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    try:
        with open(os.path.join(a.bench, "summary.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        print("mkinputs.py: %s (no per-benchmark tables)" % e, file=sys.stderr)
    by = {}
    for r in rows:
        by.setdefault(r["benchmark"], []).append(r)
    gen = ["%% written by paper/mkinputs.py from %s -- do not edit" % os.path.join(a.bench, "summary.csv")]
    for name, rows_all in by.items():
        safe = re.sub(r"[^A-Za-z0-9_-]", "_", name)
        # the benchmark's checks (rows with a pass/fail verdict) in its section; all rows are in the
        # appendix (summary.tex). A benchmark without checks shows all its rows.
        rs = [r for r in rows_all if r["pass"]] or rows_all
        gen.append("\\rnbenchmark{%s}" % safe)
        with open(os.path.join(a.out, "table-%s.tex" % safe), "w") as f:
            f.write("%% written by paper/mkinputs.py -- do not edit\n")
            cols = "".join(">{\\raggedright\\arraybackslash}p{%s\\linewidth}" % w
                           for w in ("0.325", "0.12", "0.12", "0.12", "0.15"))
            head = "metric & reference & FV & SPH & tolerance & \\\\\n"
            # a longtable (long benchmarks break across pages); the caption text is \rntablecaption,
            # set by \benchtable in runout.tex
            f.write("\\begin{longtable}{@{}%sl@{}}\n" % cols)
            f.write("\\caption{\\rntablecaption}\\label{tab:%s}\\\\\n" % safe)
            f.write("\\toprule\n" + head + "\\midrule\n\\endfirsthead\n")
            f.write("\\multicolumn{6}{@{}l}{\\emph{(continued)}}\\\\\n\\toprule\n" + head +
                    "\\midrule\n\\endhead\n\\bottomrule\n\\endlastfoot\n")
            for r in rs:
                key = "%s/%s" % (r["benchmark"], r["key"])
                f.write("%s & \\rn{%s/ref} & \\rn{%s/fv} & \\rn{%s/sph} & %s & %s \\\\\n"
                        % (tex_escape(r["metric"]), key, key, key, tex_escape(r["tolerance"]),
                           "\\rnpass{%s}" % tex_escape(r["pass"])))
            f.write("\\end{longtable}\n")
    nfig = 0
    if os.path.isdir(a.bench):
        for name in sorted(os.listdir(a.bench)):
            d = os.path.join(a.bench, name)
            if not os.path.isdir(d):
                continue
            stems = {}
            for fn in sorted(os.listdir(d)):
                stem, ext = os.path.splitext(fn)
                if ext in (".pdf", ".png"):
                    # the PDF when both exist (vector)
                    if stems.get(stem) != ".pdf":
                        stems[stem] = ext
            for stem, ext in sorted(stems.items()):
                if re.fullmatch(r"[A-Za-z0-9_.+-]+", name + stem):
                    gen.append("\\rnfigfile{%s/%s}{%s}" % (name, stem, ext))
                    nfig += 1
    with open(os.path.join(a.out, "generated.tex"), "w") as f:
        f.write("\n".join(gen) + "\n")
    print("mkinputs.py: %d benchmarks with summary rows, %d figures in %s" % (len(by), nfig, a.bench))
    return 0


if __name__ == "__main__":
    sys.exit(main())
