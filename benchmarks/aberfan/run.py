#!/usr/bin/env python3
"""Aberfan benchmark (seed 003, issue 6 item 5): an Aberfan-like flowslide of colliery spoil on a
synthetic analogue of the terrain built to the published geometry (not the real DEM): a tip 67 m high
from its toe on a 12 deg hillside, the front of the tip released, a low divide 275 m below the toe that
splits the flow into two lobes, the valley floor 500 m below the toe. Parameters of seed 003 Table 2
(Perzyna law, Hungr erosion, consolidating basal pore pressure). Runs FV, and SPH when `runout check`
accepts the case. Writes into --out: the DEM and release rasters (ESRI ASCII), the case file, the output,
depth maps at 0, 10, 20, 30, 45, 50 s, basal pore-pressure maps at 0, 2, 5, 10 s, the front/speed series,
aberfan.csv (series), zones.csv and summary.csv.

    run.py --runout PATH --out DIR [--build DIR] [--quick]
"""
import argparse, csv, math, os, sys, time

import numpy as np

sys.dont_write_bytecode = True   # nothing written into the source folder
here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)
sys.path.insert(0, os.path.join(here, ".."))
import bench  # noqa: E402
import fieldlib as fl  # noqa: E402

B = "aberfan"
G = 9.81

# ---- published numbers (seed 003 section 3.1, Table 1) ----
TIP_HEIGHT = 67.0        # m, tip height from its toe
SLOPE_DEG = 12.0         # deg, underlying terrain
SPLIT_DIST = 275.0       # m, travel before division into two lobes
RUNOUT_OBS = 600.0       # m, longest distance travelled
BUILDINGS_DIST = 500.0   # m, travel of the south lobe before the buildings
V_OBS = (4.5, 9.0)       # m/s, estimated velocities

# ---- seed 003 Table 2 ----
TAN_PHI, PERZ_N, PERZ_GAMMA = 0.726, 1.0, 0.001
RHO_MIX = 1740.0         # kg/m^3
E_S = 65e-4              # Hungr erosion coefficient (1/m)
CV_SEED = 65e-5          # m^2/s
PW_REL = 0.8             # initial basal pore pressure / liquefaction value
HW_REL = 0.4             # basal saturated layer / total depth

# ---- chosen here (the seed does not give them; README) ----
V_RELEASE = 1.07e5       # m^3, the flowslide volume usually cited (140 000 cubic yards)
REPOSE_DEG = 35.0        # deg, face angle of the tip (loose colliery spoil)
PLATEAU_R = 40.0         # m, radius of the tip's flat crest
POROSITY, RHO_W = 0.4, 1000.0
RHO_S = (RHO_MIX - POROSITY * RHO_W) / (1 - POROSITY)   # so that the mixture density is 1740
CV = CV_SEED / HW_REL ** 2  # the cosine mode over the whole depth with the saturated layer's drainage length
ERODIBLE = 1.0           # m, erodible depth of the hillside cover
FLOOR_DEG = 2.0          # deg, valley floor
RIDGE_H, RIDGE_SIGMA, RIDGE_OFFSET = 8.0, 10.0, 25.0     # m: the divide (height, Gaussian width, north offset)
HOLLOW_DEG, HOLLOW_Y = 5.0, 150.0  # the hillside is a shallow hollow: cross slope 5 deg at 150 m from the axis
T_END = 90.0


def terrain(dx):
    """DEM (with the static rear of the tip), release depths, and the geometry dictionary."""
    t12, trep = math.tan(math.radians(SLOPE_DEG)), math.tan(math.radians(REPOSE_DEG))
    xa = 160.0                                   # x of the tip's apex (centre of its crest)
    # apex height A above the ground at xa such that crest - toe = TIP_HEIGHT:
    # crest = zg(xa) + A - trep R_p; toe at r_t = A / (trep - t12) downslope, where zg = zg(xa) - t12 r_t
    A = (TIP_HEIGHT + trep * PLATEAU_R) / (1 + t12 / (trep - t12))
    r_toe = A / (trep - t12)
    x_toe = xa + r_toe
    x_floor = x_toe + BUILDINGS_DIST             # centre of the hillside-to-floor transition (100 m long)
    lx, ly = x_toe + 1300.0, 600.0
    nx, ny = int(round(lx / dx)), int(round(ly / dx))
    x = (np.arange(nx) + 0.5) * dx
    y = (np.arange(ny) + 0.5) * dx
    yc = ly / 2
    # hillside profile: slope 12 deg, a smooth (cosine) transition of 100 m to the 2 deg floor
    xf = np.linspace(0, lx, 20001)
    w = np.clip((xf - (x_floor - 50.0)) / 100.0, 0, 1)
    tanp = t12 + (math.tan(math.radians(FLOOR_DEG)) - t12) * (0.5 - 0.5 * np.cos(np.pi * w))
    zf = 400.0 - np.concatenate([[0], np.cumsum(0.5 * (tanp[1:] + tanp[:-1]) * np.diff(xf))])
    zg1 = np.interp(x, xf, zf)
    X, Y = np.meshgrid(x, y)
    zg = np.repeat(zg1[None, :], ny, axis=0)
    zg = zg + math.tan(math.radians(HOLLOW_DEG)) / (2 * HOLLOW_Y) * (Y - yc) ** 2
    # the divide: a Gaussian ridge from SPLIT_DIST below the toe (30 m ramp), north of the axis
    ramp = np.clip((X - (x_toe + SPLIT_DIST)) / 30.0, 0, 1)
    zg = zg + RIDGE_H * ramp * np.exp(-0.5 * ((Y - (yc + RIDGE_OFFSET)) / RIDGE_SIGMA) ** 2)
    # the tip: cone of face angle REPOSE_DEG with a flat crest, on the hillside
    za = float(np.interp(xa, x, zg1)) + A
    r = np.hypot(X - xa, Y - yc)
    surf = np.minimum(za - trep * PLATEAU_R, za - trep * r)
    thick = np.maximum(0.0, surf - zg)
    # release: the front of the tip, the spoil above a planar failure surface through the toe
    # z_f = z_toe + tan(alpha) (x_toe - x), alpha such that the released volume is V_RELEASE
    z_toe_ground = float(np.interp(x_toe, x, zg1))
    def split(alpha):
        zf = z_toe_ground + math.tan(alpha) * (x_toe - X)
        base = np.maximum(zg, np.minimum(zg + thick, zf))
        return zg + thick - base, base
    lo, hi = math.atan(t12), math.atan(trep)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if float(split(mid)[0].sum() * dx * dx) > V_RELEASE else (lo, mid)
    alpha = 0.5 * (lo + hi)
    rel, z = split(alpha)
    rel = np.where(rel > 1e-3, rel, 0.0)
    x_cut = float(X[rel > 0].min())
    geo = dict(nx=nx, ny=ny, dx=dx, x=x, y=y, yc=yc, xa=xa, A=A, x_toe=x_toe, x_cut=x_cut, x_floor=x_floor,
               z_toe=float(np.interp(x_toe, x, zg1)), z_crest=za - trep * PLATEAU_R,
               v_release=float(rel.sum() * dx * dx), h_release_max=float(rel.max()),
               x_split=x_toe + SPLIT_DIST, y_ridge=yc + RIDGE_OFFSET,
               alpha_deg=math.degrees(alpha))
    return z, rel, geo


def case_text(geo, method="fv"):
    return """# Aberfan-like flowslide (seed 003): %s
[terrain]
type = esri
file = aberfan_dem.asc
boundary = open
[release]
type = raster
file = aberfan_release.asc
porosity = %g
pore_pressure = %g              ; seed 003 Table 2 p_w^rel
[material]
rho_s = %.6g                  ; with rho_w and porosity: mixture 1740 kg/m^3 (Table 2)
rho_w = %g
[rheology]
law = perzyna                   ; seed 003 Eq. 4, Table 2
tan_phi = %g
perzyna_n = %g
perzyna_gamma = %g
[consolidation]
model = cosine
cv = %.6g                   ; Table 2 C_v / h_w^rel^2 (drainage length of the basal layer)
[erosion]
law = hungr                     ; Table 2 e_R
e_s = %g
max_depth = %g
bed_porosity = %g
[solver]
method = %s
t_end = %g
stop_speed = 0.05              ; end once everything is (nearly) at rest
threads = 1                     ; one thread: on the shared 2-core machine OpenMP threads were 3-10x slower
[output]
interval = 1
title = "Aberfan-like flowslide, %s"
""" % (fl.ANALOGUE, POROSITY, PW_REL, RHO_S, RHO_W, TAN_PHI, PERZ_N, PERZ_GAMMA, CV, E_S, ERODIBLE,
       POROSITY, method, T_END, fl.ANALOGUE)


def lobes(dep, maxdepth, geo, thresh):
    """Where the flow divides: the first x below the toe from which, over at least 50 m downslope, the
    footprint of the flow (maximum depth over the run > 1 m) is in two or more separate parts across y
    (distance from the toe); and the deposit volumes (dep > thresh) south and north of the divide
    beyond the terrain's split point."""
    x, y, dx = geo["x"], geo["y"], geo["dx"]
    foot = np.nan_to_num(maxdepth) > 1.0
    two = np.array([np.count_nonzero(np.diff(np.concatenate([[0], foot[:, i].astype(int), [0]])) == 1) >= 2
                    for i in range(len(x))])
    need = max(1, int(round(50.0 / dx)))
    x_two = None
    for i in np.nonzero(x > geo["x_toe"])[0]:
        if i + need <= len(x) and two[i:i + need].all():
            x_two = float(x[i])
            break
    wet = np.nan_to_num(dep) > thresh
    beyond = x[None, :] > geo["x_split"]
    south = np.nansum(np.where(wet & beyond & (y[:, None] < geo["y_ridge"]), dep, 0)) * dx * dx
    north = np.nansum(np.where(wet & beyond & (y[:, None] >= geo["y_ridge"]), dep, 0)) * dx * dx
    return x_two, float(south), float(north)


def front_series(nc, geo, thresh):
    """Front position (m from the toe of the tip): the largest x of a cell deeper than thresh, per snapshot,
    measured from the toe (so the release's own front starts at 0)."""
    from netCDF4 import Dataset
    with Dataset(nc) as f:
        f.set_auto_mask(True)
        h = np.ma.filled(f["depth"][:].astype(float), 0.0)
    x = geo["x"]
    return np.array([(x[(hk > thresh).any(axis=0)].max() if (hk > thresh).any() else geo["x_toe"]) - geo["x_toe"]
                     for hk in h])


def analyse(d, geo):
    x, y, dx = geo["x"], geo["y"], geo["dx"]
    dep = d["deposit_depth"]
    thresh = 0.1  # m: deposit edge
    wet = np.nan_to_num(dep) > thresh
    X = np.repeat(x[None, :], len(y), axis=0)
    runout = float(X[wet].max() - geo["x_toe"]) if wet.any() else 0.0
    reach = float(X[np.nan_to_num(d["max_depth"]) > thresh].max() - geo["x_toe"])
    d["front"] = front_series(d["_file"], geo, thresh)
    vf, t90 = fl.front_speed(d["time"], d["front"])
    x_two, south, north = lobes(dep, d["max_depth"], geo, thresh)
    v_dep = float(np.nansum(dep) * dx * dx)
    return dict(runout=runout, reach=reach, front_speed=vf, t90=t90,
                mean_speed_max=float(np.nanmax(d["mean_speed"])),
                max_speed=float(np.nanmax(d["max_speed"])),
                split=(x_two - geo["x_toe"]) if x_two is not None else float("nan"),
                south=south, north=north, v_dep=v_dep, v_final=float(d["volume"][-1]),
                mass_err=float(np.nanmax(np.abs(d["mass_error"]))),
                h_school=float(np.nanmax(np.where(X > geo["x_toe"] + BUILDINGS_DIST - 50, dep, np.nan))))


def figures(out, res, geo, z):
    plt = bench.figure_backend()
    x, y = geo["x"], geo["y"]
    for solver in ("fv", "sph"):
        if res[solver] is None:
            continue
        nc = res[solver][0]
        # depth maps
        fig, axs = plt.subplots(2, 3, figsize=(13, 6.4), constrained_layout=True)
        hmax = float(np.nanmax(fl.load(nc)["max_depth"]))
        for ax, t in zip(axs.flat, (0, 10, 20, 30, 45, 50)):
            h, tt = fl.frame(nc, "depth", t)
            im = fl.map_panel(ax, x, y, z, h, "", cmap="viridis", vmin=0, vmax=min(hmax, 30), thresh=0.05)
            ax.set_title("t = %g s" % tt, fontsize=9)
        fig.colorbar(im, ax=axs, shrink=0.7, label="vertical flow depth (m)")
        fig.suptitle("Aberfan-like flowslide, %s: flow depth (seed 003 Table 2 parameters)\n%s"
                     % (solver.upper(), fl.ANALOGUE), fontsize=10)
        bench.save(fig, out, "depth-maps-" + solver)
        plt.close(fig)
        # basal pore pressure maps
        fig, axs = plt.subplots(2, 2, figsize=(10, 6.6), constrained_layout=True)
        p0, _ = fl.frame(nc, "pore_pressure_base", 0)
        pmax = float(np.nanmax(p0)) / 1e3 if np.isfinite(np.nanmax(p0)) else 1.0
        for ax, t in zip(axs.flat, (0, 2, 5, 10)):
            p, tt = fl.frame(nc, "pore_pressure_base", t)
            h, _ = fl.frame(nc, "depth", t)
            p = np.where(np.nan_to_num(h) > 0.05, p / 1e3, np.nan)
            im = fl.map_panel(ax, x, y, z, p, "", cmap="plasma", vmin=0, vmax=pmax)
            ax.set_xlim(geo["xa"] - 150, geo["x_toe"] + 350)
            ax.set_title("t = %g s" % tt, fontsize=9)
        fig.colorbar(im, ax=axs, shrink=0.7, label="basal excess pore pressure (kPa)")
        fig.suptitle("Aberfan-like flowslide, %s: basal excess pore pressure\n%s" % (solver.upper(), fl.ANALOGUE),
                     fontsize=10)
        bench.save(fig, out, "pore-pressure-maps-" + solver)
        plt.close(fig)
        # maximum speed and deposit
        d = fl.load(nc)
        fig, axs = plt.subplots(1, 2, figsize=(13, 4.4), constrained_layout=True)
        fl.map_panel(axs[0], x, y, z, d["max_speed"], "maximum speed (m/s)", cmap="magma", thresh=0.05, fig=fig)
        fl.map_panel(axs[1], x, y, z, d["deposit_depth"], "deposit depth at t = %g s (m)" % d["time"][-1],
                     cmap="cividis", thresh=0.1, fig=fig)
        for ax in axs:
            ax.axvline(geo["x_toe"] + RUNOUT_OBS, color="r", ls="--", lw=1)
            ax.axvline(geo["x_split"], color="w", ls=":", lw=1)
        axs[0].set_title("maximum speed; red: observed runout 600 m from the toe, white: split at 275 m",
                         fontsize=8)
        axs[1].set_title("deposit", fontsize=9)
        fig.suptitle("Aberfan-like flowslide, %s\n%s" % (solver.upper(), fl.ANALOGUE), fontsize=10)
        bench.save(fig, out, "speed-deposit-" + solver)
        plt.close(fig)
    # series
    fig, axs = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for solver, ls in (("fv", "-"), ("sph", "--")):
        if res[solver] is None:
            continue
        d = fl.load(res[solver][0])
        fr = front_series(res[solver][0], geo, 0.1)
        axs[0].plot(d["time"], fr, ls, label=solver.upper())
        axs[1].plot(d["time"], d["mean_speed"], ls, label=solver.upper() + " volume-weighted mean")
        axs[1].plot(d["time"][1:], np.diff(fr) / np.diff(d["time"]), ls, alpha=0.5, label=solver.upper() + " front")
    axs[0].axhline(RUNOUT_OBS, color="r", ls=":", label="observed runout (600 m)")
    axs[0].axhline(SPLIT_DIST, color="gray", ls=":", label="observed split (275 m)")
    axs[1].axhspan(V_OBS[0], V_OBS[1], color="r", alpha=0.15, label="observed 4.5-9 m/s")
    axs[0].set_xlabel("time (s)"); axs[0].set_ylabel("front distance from the toe of the tip (m)")
    axs[1].set_xlabel("time (s)"); axs[1].set_ylabel("speed (m/s)")
    for ax in axs:
        ax.grid(alpha=0.3); ax.legend(fontsize=7)
    fig.suptitle("Aberfan-like flowslide: front and speed against the observations\n" + fl.ANALOGUE, fontsize=10)
    bench.save(fig, out, "front-speed")
    plt.close(fig)
    # terrain
    fig, ax = plt.subplots(figsize=(9, 4.6), constrained_layout=True)
    rel = np.loadtxt(os.path.join(out, "aberfan_release.asc"), skiprows=6)[::-1]
    fl.map_panel(ax, x, y, z, np.where(rel > 0, rel, np.nan), "release depth (m)", cmap="viridis", fig=fig,
                 contours=20)
    ax.axvline(geo["x_toe"], color="w", lw=0.8)
    ax.set_title("terrain and release: tip %.0f m high from toe on %g deg, divide from %g m, floor from %g m\n%s"
                 % (geo["z_crest"] - geo["z_toe"], SLOPE_DEG, SPLIT_DIST, BUILDINGS_DIST, fl.ANALOGUE), fontsize=9)
    bench.save(fig, out, "terrain")
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runout", required=True)
    ap.add_argument("--out", default="out/aberfan")
    ap.add_argument("--build", default=".")
    ap.add_argument("--quick", action="store_true", help="10 m cells instead of 4 m")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    t0 = time.time()
    dx = 10.0 if a.quick else 4.0
    z, rel, geo = terrain(dx)
    fl.write_esri(os.path.join(a.out, "aberfan_dem.asc"), z, 0.0, 0.0, dx)
    fl.write_esri(os.path.join(a.out, "aberfan_release.asc"), rel, 0.0, 0.0, dx)
    print("aberfan: %d x %d cells of %g m; tip %.1f m high from toe, release %.0f m^3 (max %.1f m)"
          % (geo["nx"], geo["ny"], dx, geo["z_crest"] - geo["z_toe"], geo["v_release"], geo["h_release_max"]))
    res = fl.run_solvers(a.runout, case_text(geo), a.out, B)
    an = {s: (analyse(fl.load(res[s][0]), geo) if res[s] else None) for s in ("fv", "sph")}
    figures(a.out, res, geo, z)
    # series table
    with open(os.path.join(a.out, "aberfan.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["solver", "time_s", "front_from_toe_m", "mean_speed_m_s", "volume_m3", "mass_error"])
        for s in ("fv", "sph"):
            if res[s]:
                d = fl.load(res[s][0])
                fr = front_series(res[s][0], geo, 0.1)
                for k in range(len(d["time"])):
                    w.writerow([s, d["time"][k], fr[k],
                                d["mean_speed"][k], d["volume"][k], d["mass_error"][k]])
    with open(os.path.join(a.out, "geometry.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["quantity", "value"])
        for k in ("dx", "nx", "ny", "xa", "A", "x_toe", "x_cut", "x_split", "x_floor", "z_toe", "z_crest",
                  "v_release", "h_release_max", "y_ridge", "alpha_deg"):
            w.writerow([k, geo[k]])
    g = lambda s, k: an[s][k] if an[s] else None
    lo, hi = V_OBS
    rows = []
    tol = 0.15
    rf, rs = g("fv", "runout"), g("sph", "runout")
    rows.append(bench.row(B, "runout", "runout from the toe of the tip, deposit > 0.1 m (m)", RUNOUT_OBS, rf, rs,
                          "within 15 %", all(abs(v - RUNOUT_OBS) <= tol * RUNOUT_OBS for v in (rf, rs) if v is not None)))
    rows.append(bench.row(B, "reach", "farthest wet cell over the run, from the toe (m)", RUNOUT_OBS,
                          g("fv", "reach"), g("sph", "reach"), "", None))
    inr = lambda v: v is None or (lo <= v <= hi)
    vf, vs = g("fv", "front_speed"), g("sph", "front_speed")
    rows.append(bench.row(B, "v_front", "mean front speed to 90 % of the front's travel (m/s)", "4.5-9", vf, vs,
                          "in the observed range", inr(vf) and inr(vs)))
    mf, ms = g("fv", "mean_speed_max"), g("sph", "mean_speed_max")
    rows.append(bench.row(B, "v_mean", "peak volume-weighted mean speed (m/s)", "4.5-9", mf, ms,
                          "in the observed range", inr(mf) and inr(ms)))
    rows.append(bench.row(B, "v_max", "largest local speed (m/s)", "-", g("fv", "max_speed"), g("sph", "max_speed"),
                          "", None))
    sf, ss = g("fv", "split"), g("sph", "split")
    okf = lambda v: v is None or (math.isfinite(v) and abs(v - SPLIT_DIST) <= tol * SPLIT_DIST)
    rows.append(bench.row(B, "split", "distance from the toe where the flow divides in two (m)", SPLIT_DIST, sf, ss,
                          "within 15 % (divide placed at 275 m)", okf(sf) and okf(ss)))
    shf = (g("fv", "south") / max(g("fv", "south") + g("fv", "north"), 1e-30)) if an["fv"] else None
    shs = (g("sph", "south") / max(g("sph", "south") + g("sph", "north"), 1e-30)) if an["sph"] else None
    oks = lambda v: v is None or v > 0.5
    rows.append(bench.row(B, "south_share", "share of the deposit beyond the split in the south lobe", "> 0.5",
                          shf, shs, "south lobe the larger", oks(shf) and oks(shs)))
    rows.append(bench.row(B, "h_floor", "largest deposit depth from 450 m below the toe (m)", 10.0,
                          g("fv", "h_school"), g("sph", "h_school"), "seed: ~10 m at the school", None))
    rows.append(bench.row(B, "v_release", "released volume (m^3)", V_RELEASE, geo["v_release"],
                          geo["v_release"] if an["sph"] else None, "", None))
    vef = (g("fv", "v_final") - geo["v_release"]) if an["fv"] else None
    ves = (g("sph", "v_final") - geo["v_release"]) if an["sph"] else None
    rows.append(bench.row(B, "v_gain", "volume at the end minus released (eroded - outflow) (m^3)", "-", vef, ves, "",
                          None))
    me_f, me_s = g("fv", "mass_err"), g("sph", "mass_err")
    rows.append(bench.row(B, "mass", "max |released + eroded - outflow - volume| / released", 0.0, me_f, me_s,
                          "< 1e-10", all(v < 1e-10 for v in (me_f, me_s) if v is not None)))
    rows.append(bench.row(B, "wall", "wall time of the run, %g m cells (s)" % dx, "-", res["fv"][1],
                          res["sph"][1] if res["sph"] else None, "", None))
    rows.append(bench.row(B, "wall_total", "wall time of run.py (s)", "-", time.time() - t0, None, "", None))
    rows += fl.sph_failure_rows(B, [(B, res["sph_msg"])])
    return bench.write_summary(a.out, rows)


if __name__ == "__main__":
    sys.exit(main())
