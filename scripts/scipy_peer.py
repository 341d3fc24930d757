#!/usr/bin/env python3
"""The SciPy peer of the FMU (issue 5): the same 11-DOF equations written plainly with SciPy.

This is what an engineer would write instead of using the FMU: the lubricated idle-rattle
model of thesis chapters 3–4 (two-flank films, eq. 3.6–3.26 and 3.40, Petrov drag 3.27,
preloaded Hertzian bearings 4.16–4.21, equations of motion 4.1–4.15) as one right-hand side
f(t, y) vectorised with NumPy over the 7 pairs × 2 flanks × 6 tooth slots, integrated by
``scipy.integrate.solve_ivp`` (LSODA by default, Radau on request). It is written from the
thesis, the shared errata and the model description in src/physics/*.rs — not a translation
of the Rust code path: geometry is derived here from the TOML (and checked against
``idle-rattle inspect reference --json``), and the initial steady films are found here by
root finding (scipy.optimize.brentq).

It runs on the same case as the FMU benchmark (reference transaxle, 810 rpm with the default
engine orders, 39.4 °C; the excitation of src/excitation.rs, here evaluated analytically at
every t), in the same process run: the converged reference (the FMU in production mode at a
tolerance 100× tighter) and the FMU at its default settings are run by
``scripts/bench_fmu.py``'s code over the same span, and the accuracy of each — RMS wheel
accelerations at the communication points of the window, minimum drive films over the
window — is measured against that reference. The headline is the ratio of wall times at
equal or better accuracy. The FMU runs ``--repeats`` times before the first peer run and
again after every peer run, and each peer run is set against the median of the FMU runs
just before and after it: on the shared host the same FMU run has taken 0.008 s and 0.016 s
a minute apart (session 21), so FMU runs made only at the start would carry the host's
drift into the ratio. The peer runs ``--peer-repeats`` times at each tolerance (default 3),
each run between two sets of FMU runs, and the tolerance's ratio is the median of its runs'
ratios (session 31: one burst of load around a single peer run had put the figure at 91×
where the runs before and after gave 122–136×).

The peer is slow, so the default span is short (0.05 s settle + 0.05 s window).

Use:  .venv/bin/python scripts/scipy_peer.py [--settle 0.05] [--window 0.05]
      [--method LSODA|Radau] [--tolerances 1e-8,1e-9,1e-10] [--json OUT.json] [--cli PATH]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import statistics
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_fmu  # noqa: E402  (same directory)

ROOT = Path(__file__).resolve().parent.parent
TOML = ROOT / "resources" / "reference-transaxle.toml"
CLI = ROOT / "target" / "release" / "idle-rattle"

PAIRS = 7
REVERSE = 6
TEETH = 6  # tooth slots per flank (the Rust model's MAX_TEETH)
HERTZ = 10.0 / 9.0  # eq. 4.16
SHAFT0 = 7  # q = (φ1..φ7, x1, y1, x2, y2)


class Gearbox:
    """Constants of the reference transaxle, derived from the TOML (SI units, arrays over
    the 7 pairs in thesis order)."""

    def __init__(self, toml_path: Path = TOML, temperature: float = bench_fmu.OIL_TEMPERATURE):
        d = tomllib.loads(Path(toml_path).read_text())
        pairs = d["pairs"]
        f = lambda key: np.array([float(p.get(key, 0.0)) for p in pairs])  # noqa: E731
        z_p, z_w = f("pinion_teeth"), f("wheel_teeth")
        m_n = f("normal_module_mm") * 1e-3
        alpha_n = np.radians(f("normal_pressure_angle_deg"))
        beta = np.radians(f("helix_angle_deg"))
        x_p, x_w = f("pinion_profile_shift"), f("wheel_profile_shift")
        # Section 3.3: transverse pressure angle, base helix angle, base radii.
        alpha_t = np.arctan(np.tan(alpha_n) / np.cos(beta))
        beta_b = np.arctan(np.tan(beta) * np.cos(alpha_t))
        r_p_ref = z_p * m_n / (2 * np.cos(beta))
        r_w_ref = z_w * m_n / (2 * np.cos(beta))
        r_bp, r_bw = r_p_ref * np.cos(alpha_t), r_w_ref * np.cos(alpha_t)
        c_c = f("centre_distance_mm") * 1e-3
        # Working pressure angle of the operating centre distance (profile-shifted pairs).
        alpha_wt = np.arccos((r_bp + r_bw) / c_c)
        r_op = r_p_ref + (f("pinion_addendum") + x_p) * m_n
        r_ow = r_w_ref + (f("wheel_addendum") + x_w) * m_n
        action = c_c * np.sin(alpha_wt)  # ρ_p + ρ_w along the line of action
        pinion_path = np.sqrt(r_op**2 - r_bp**2)
        wheel_path = np.sqrt(r_ow**2 - r_bw**2)
        z_act = pinion_path + wheel_path - action  # eq. 3.4
        face = f("face_width_mm") * 1e-3
        p_tb = 2 * np.pi * r_bp / z_p
        l_act = np.hypot(z_act, face)  # eq. 3.7
        gamma = np.arctan2(z_act, face)  # eq. 3.8
        self.z_p, self.z_w = z_p, z_w
        self.r_bp, self.r_bw = r_bp, r_bw
        self.r_p = r_bp / np.cos(alpha_wt)  # operating pitch radii
        self.r_w = r_bw / np.cos(alpha_wt)
        self.cycle = z_act / r_bp  # φ_mp, eq. 3.5
        self.l_act = l_act
        self.sin_gamma = z_act / l_act
        self.l_pitch = p_tb * np.cos(beta_b) / np.sin(gamma + beta_b)  # eq. 3.9
        self.z_act = z_act
        self.wheel_path = wheel_path
        self.action = action
        self.cos_bb = np.cos(beta_b)
        self.length = face / np.cos(beta_b)  # L of eq. 3.25
        # Errata 1 at the operating pitch circles: the normal gap per transverse s is
        # cos α_wt cos β_b (the normal approach of involute flanks is r_b Δφ cos β_b), and
        # the radial share of the normal force sin α_wt cos β_b (eq. 4.8).
        self.gap = np.cos(alpha_wt) * np.cos(beta_b)
        self.sin_an = np.sin(alpha_wt) * np.cos(beta_b)
        self.sin_at = np.sin(alpha_wt)
        self.backlash = f("backlash_um") * 1e-6
        self.ratio = z_p / z_w
        self.eps_alpha = z_act / p_tb
        self.overlap = face * np.sin(beta) / (np.pi * m_n)
        self.alpha_wt = alpha_wt
        self.c_c = c_c
        # Lubricant (Vogel) and Petrov drag (textbook concentric journal, errata 5).
        lub = d["lubricant"]
        if lub.get("law") != "vogel":
            raise SystemExit("this peer implements the Vogel viscosity law only")
        self.temperature = temperature  # oil temperature [°C]
        self.eta = lub["a"] * math.exp(lub["b"] / (temperature + lub["c"]))
        if d["drag"]["petrov"] != "textbook":
            raise SystemExit("this peer implements the textbook Petrov form only")
        r_bore = f("bore_radius_mm") * 1e-3
        self.drag = (2 * np.pi * self.eta * r_bore**3 * f("bore_length_mm") * 1e-3
                     / (f("bore_clearance_um") * 1e-6))
        # Shaft triangle (figure 4.2): ε1 at shaft 1, ε2 at shaft 2, law of cosines.
        a1, a2, a12 = c_c[0], c_c[4], c_c[REVERSE]
        e1 = math.acos((a1**2 + a12**2 - a2**2) / (2 * a1 * a12))
        e2 = math.acos((a2**2 + a12**2 - a1**2) / (2 * a2 * a12))
        eps = [e1, e2]
        for k, sh in enumerate(d["shafts"][:2]):
            if "epsilon_deg" in sh:
                eps[k] = math.radians(sh["epsilon_deg"])
        e1, e2 = eps
        self.epsilon = (e1, e2)
        # ∂s/∂(x1, y1, x2, y2) (eq. 4.13–4.15) and the radial force direction (4.7–4.11).
        ds = np.zeros((PAIRS, 4))
        radial = np.zeros((PAIRS, 4))
        ds[:4, 1] = 1.0
        radial[:4, 0] = 1.0
        ds[4:6, 3] = 1.0
        radial[4:6, 2] = 1.0
        ds[REVERSE] = [-math.sin(e1), -math.cos(e1), math.sin(e2), -math.cos(e2)]
        radial[REVERSE] = [math.cos(e1), -math.sin(e1), math.cos(e2), math.sin(e2)]
        self.ds, self.radial = ds, radial
        m1, m2 = d["shafts"][0]["mass"], d["shafts"][1]["mass"]
        self.mass = np.concatenate([f("wheel_inertia"), [m1, m1, m2, m2]])
        b = d["bearings"]
        self.bearing_k = np.array([x["stiffness"] for x in b])
        self.bearing_pre = np.array([x.get("preload_um", 0.0) * 1e-6 for x in b])
        self.bearing_gap = np.array([x.get("radial_clearance_um", 0.0) * 1e-6 for x in b])
        self.s0 = np.zeros(PAIRS)

    def check_against_cli(self, cli: Path = CLI) -> None:
        """The derived geometry agrees with `idle-rattle inspect reference --json`."""
        if not cli.is_file():
            print(f"# ({cli} not built: geometry not cross-checked)")
            return
        out = subprocess.run([str(cli), "inspect", "reference", "--json", "--speed-rpm", "810",
                              "--oil-temp", repr(self.temperature)],
                             check=True, capture_output=True, text=True).stdout
        ref = json.loads(out)
        checks = [("oil viscosity", self.eta, ref["oil_viscosity_pa_s"])]
        checks += [(f"epsilon {k + 1}", math.degrees(self.epsilon[k]), ref["epsilon_deg"][k])
                   for k in range(2)]
        for i, p in enumerate(ref["pairs"]):
            checks += [
                (f"{p['name']} r_bp", self.r_bp[i] * 1e3, p["pinion_base_radius_mm"]),
                (f"{p['name']} r_w", self.r_w[i] * 1e3, p["wheel_pitch_radius_mm"]),
                (f"{p['name']} Z_act", self.z_act[i] * 1e3, p["line_of_action_mm"]),
                (f"{p['name']} eps_alpha", self.eps_alpha[i], p["transverse_contact_ratio"]),
                (f"{p['name']} eps_beta", self.overlap[i], p["overlap_ratio"]),
                (f"{p['name']} L", self.length[i] * 1e3, p["contact_line_length_mm"]),
            ]
        bad = [(n, a, b) for n, a, b in checks if abs(a / b - 1.0) > 1e-9]
        if bad:
            raise SystemExit(f"peer geometry disagrees with idle-rattle inspect: {bad}")


def contacts(g: Gearbox, angle: np.ndarray):
    """Teeth in contact at pinion angles `angle` (shape (..., 7)): ρ_p, ρ_w, r_eq and the
    mask of teeth in contact, shape (..., 7, TEETH). Eq. 3.6 (phase in the mesh cycle),
    3.10–3.14 (diagonal scheme), 3.15 with transverse radii and 3.17 (errata)."""
    phase = np.mod(angle, g.cycle)
    l_main = phase * g.r_bp / g.sin_gamma
    behind = np.floor(l_main / g.l_pitch)
    front = np.floor((g.l_act - l_main) / g.l_pitch)
    total = np.minimum(behind + front + 1, TEETH)
    n = np.arange(TEETH)
    diag = l_main[..., None] + (n - behind[..., None]) * g.l_pitch[:, None]
    pos = np.clip(diag * g.sin_gamma[:, None], 0.0, g.z_act[:, None])
    rho_w = g.wheel_path[:, None] - pos
    rho_p = g.action[:, None] - rho_w
    r_eq = rho_p * rho_w / ((rho_p + rho_w) * g.cos_bb[:, None])
    mask = n < total[..., None]
    return rho_p, rho_w, np.where(mask, r_eq, 0.0)


def flank_force(g: Gearbox, rho_p, rho_w, r_eq, w_p, w_w, h, hdot):
    """Eq. 3.19–3.25 summed over the teeth of each flank: the normal film force W ≥ 0 and
    the friction sum Σ |u_s| √r_eq of eq. 3.40 (shapes (7,))."""
    cb = g.cos_bb[:, None]
    u = 0.5 * cb * (w_p[:, None] * rho_p + w_w[:, None] * rho_w)  # entraining, eq. 3.21
    u_s = cb * (w_p[:, None] * rho_p - w_w[:, None] * rho_w)  # sliding, eq. 3.22
    sr = np.sqrt(r_eq)
    le = g.length * g.eta
    rolling = 2.0 * le * np.sum(r_eq * u, axis=-1) / h
    squeeze = np.where(hdot < 0.0,
                       3.0 * np.pi * le * np.sum(r_eq * sr, axis=-1) * (-hdot)
                       / (math.sqrt(2.0) * h * np.sqrt(h)), 0.0)
    force = np.maximum(rolling + squeeze, 0.0)  # no tension (half-Sommerfeld)
    slide = np.sum(np.abs(u_s) * sr, axis=-1)
    return force, slide


def bearing_force(g: Gearbox, d: np.ndarray, k: int) -> np.ndarray:
    """Restoring force of bearing k at shaft displacement d (eq. 4.18–4.21; preloaded rows
    or a radial clearance)."""
    if g.bearing_pre[k] > 0.0:
        a = np.maximum(g.bearing_pre[k] + d, 0.0)
        b = np.maximum(g.bearing_pre[k] - d, 0.0)
        return -g.bearing_k[k] * (a**HERTZ - b**HERTZ)
    pen = np.abs(d) - g.bearing_gap[k]
    return np.where(pen > 0.0, -np.sign(d) * g.bearing_k[k] * np.maximum(pen, 0.0)**HERTZ, 0.0)


def films(g: Gearbox, t, q, v):
    """Pinion motion and the drive/coast films of every pair (shapes (7,))."""
    phi_in, w_in, _, _ = bench_fmu.excitation(t)
    phi_p = np.full(PAIRS, float(phi_in))
    w_p = np.full(PAIRS, float(w_in))
    phi_p[REVERSE], w_p[REVERSE] = q[0], v[0]  # reverse pinion = 1st wheel (section 4.2)
    s = g.r_w * q[:PAIRS] - g.r_p * phi_p + g.ds @ q[SHAFT0:] - g.s0  # eq. 4.12–4.15
    sd = g.r_w * v[:PAIRS] - g.r_p * w_p + g.ds @ v[SHAFT0:]
    hd = 0.5 * g.backlash + g.gap * s
    hc = 0.5 * g.backlash - g.gap * s
    return phi_p, w_p, hd, hc, g.gap * sd, -g.gap * sd


def rhs(t, y, g: Gearbox):
    """dy/dt for y = (q, q̇): M q̈ = Q (eq. 4.1–4.11)."""
    q, v = y[:11], y[11:]
    phi_p, w_p, hd, hc, rd, rc = films(g, t, q, v)
    w_w = v[:PAIRS]
    cd = contacts(g, phi_p)
    cc = contacts(g, -phi_p)  # coast flank: the mirrored mesh position
    wd, sl_d = flank_force(g, *cd, w_p, w_w, hd, rd)
    wc, sl_c = flank_force(g, *cc, w_p, w_w, hc, rc)
    f_t = g.gap * (wd - wc)  # transverse film force, eq. 3.26
    w_r = -(wd + wc) * g.sin_an  # radial component, eq. 4.8 (both flanks)
    friction = np.pi * g.eta * g.length * (sl_d / np.sqrt(2 * hd) + sl_c / np.sqrt(2 * hc))
    sign = np.where(w_w >= 0.0, 1.0, -1.0)
    tf = sign * friction * g.sin_at  # eq. 3.40, transverse component
    force = np.empty(11)
    force[:PAIRS] = f_t * g.r_w - tf * g.r_w - g.drag * w_w  # eq. 4.1, 4.2, 3.27
    force[0] += -f_t[REVERSE] * g.r_p[REVERSE] + tf[REVERSE] * g.r_p[REVERSE]
    force[SHAFT0:] = g.ds.T @ f_t + g.radial.T @ w_r  # eq. 4.7–4.11
    for shaft in range(2):
        for direction in range(2):
            c = SHAFT0 + 2 * shaft + direction
            force[c] += bearing_force(g, q[c], 2 * shaft) + bearing_force(g, q[c], 2 * shaft + 1)
    return np.concatenate([v, force / g.mass])


def initial_state(g: Gearbox) -> np.ndarray:
    """Wheels turning with their pinions, shafts at rest, each pair at its steady drive film
    (the film torque balancing drag and friction, ∂h/∂t = 0, two flanks sharing the
    backlash), as the FMU starts."""
    phi_in, w_in, _, _ = bench_fmu.excitation(0.0)
    q = np.zeros(11)
    v = np.zeros(11)
    q[:REVERSE] = float(phi_in) * g.ratio[:REVERSE]
    v[:REVERSE] = float(w_in) * g.ratio[:REVERSE]
    q[REVERSE], v[REVERSE] = q[0] * g.ratio[REVERSE], v[0] * g.ratio[REVERSE]
    phi_p = np.full(PAIRS, float(phi_in))
    w_p = np.full(PAIRS, float(w_in))
    phi_p[REVERSE], w_p[REVERSE] = q[0], v[0]
    cd = contacts(g, phi_p)
    cc = contacts(g, -phi_p)
    for i in range(PAIRS):
        b = g.backlash[i]

        def balance(h, i=i, b=b):
            one = lambda arr: arr[i:i + 1]  # noqa: E731
            hh = np.array([h])
            wd, sd = flank_force_single(g, i, [one(x) for x in cd], w_p[i], v[i], hh)
            wc, sc = flank_force_single(g, i, [one(x) for x in cc], w_p[i], v[i], b - hh)
            fric = np.pi * g.eta * g.length[i] * (sd / np.sqrt(2 * h) + sc / np.sqrt(2 * (b - h)))
            return float(g.gap[i] * g.r_w[i] * (wd - wc) - g.drag[i] * v[i]
                         - fric * g.sin_at[i] * g.r_w[i])

        h0 = brentq(balance, 1e-3 * max(1e-10, b * 1e-6), b * (1 - 1e-9), xtol=1e-18, rtol=1e-15)
        s_raw = g.r_w[i] * q[i] - g.r_p[i] * phi_p[i]
        g.s0[i] = s_raw - (h0 - 0.5 * b) / g.gap[i]
    return np.concatenate([q, v])


def flank_force_single(g: Gearbox, i, contact, w_p, w_w, h):
    """Rolling film force and friction sum of one flank of pair i (∂h/∂t = 0)."""
    rho_p, rho_w, r_eq = (c[0] for c in contact)
    cb = g.cos_bb[i]
    u = 0.5 * cb * (w_p * rho_p + w_w * rho_w)
    u_s = cb * (w_p * rho_p - w_w * rho_w)
    force = max(2.0 * g.length[i] * g.eta * float(np.sum(r_eq * u)) / float(h[0]), 0.0)
    return force, float(np.sum(np.abs(u_s) * np.sqrt(r_eq)))


def run_peer(g: Gearbox, settle: float, window: float, method: str, tolerance: float,
             step: float = 1e-4):
    """Integrate [0, settle + window]; returns (wall time, RMS accelerations at the
    communication points of the window, minimum drive films over the window, evaluations).

    Tolerances: absolute, per component, in the FMU's metric — `tolerance` metres of
    normal-plane gap (wheel angle tolerance = tolerance / (r_w cos α_n cos β), shafts
    `tolerance` m), velocities the same × 1e4 /s; relative 1e-12 (the angles grow without
    bound, so a relative tolerance on them would be meaningless)."""
    y0 = initial_state(g)
    atol_q = np.concatenate([tolerance / (g.r_w * g.gap), np.full(4, tolerance)])
    atol = np.concatenate([atol_q, atol_q * 1e4])
    n = int(round((settle + window) / step))
    ns = int(round(settle / step))
    t_eval = np.arange(1, n + 1) * step
    # The span ends at the last communication point itself: settle + window can round below
    # n · step (0.01 + 0.02 < 300 · 1e-4), and solve_ivp rejects a t_eval beyond its span.
    end = t_eval[-1]
    evaluations = [0]

    def f(t, y):
        evaluations[0] += 1
        return rhs(t, y, g)

    start = time.perf_counter()
    sol = solve_ivp(f, (0.0, end), y0, method=method, t_eval=t_eval, rtol=1e-12, atol=atol,
                    dense_output=True)
    wall = time.perf_counter() - start
    if not sol.success:
        raise RuntimeError(f"solve_ivp ({method}, tolerance {tolerance:g}): {sol.message}")
    # Statistics (not timed): accelerations at the communication points of the window, and
    # the minimum drive film over the window on a 2 µs grid of the dense output.
    acc = np.array([rhs(t, sol.y[:, k], g)[11:18] for k, t in enumerate(sol.t)])[ns:]
    rms = np.sqrt(np.mean(acc**2, axis=0))
    grid = np.arange(settle, end, 2e-6)
    ys = sol.sol(grid)
    min_film = np.full(PAIRS, np.inf)
    for k in range(len(grid)):
        _, _, hd, _, _, _ = films(g, grid[k], ys[:11, k], ys[11:, k])
        min_film = np.minimum(min_film, hd)
    return wall, rms, min_film, evaluations[0]



def choose_peer(fmu_accuracy: tuple[float, float], peers: list[dict]) -> tuple[dict, bool]:
    """The peer row the headline ratio is taken against, and whether it is at equal or better
    accuracy. The rule is worst-case: a peer qualifies when its worse deviation (the larger of
    ΔRMS and Δmin film over the pairs) is at most the FMU's worse one, and the fastest such
    peer is chosen; with none, the most accurate peer by the same measure (and False). This
    is the stricter reading of "equal or better accuracy" here: the peer at atol 1e-8 m
    (ΔRMS 0.57 %, Δmin film 0.77 %) qualifies against the FMU's 0.16 / 0.98 %, though its
    RMS is worse; requiring each metric to be at least as good would pick the much slower
    atol 1e-10 m peer and a ratio several times higher. A NaN deviation counts as infinitely
    far off, on either side: a peer with one never qualifies, and an FMU with one is matched
    by no peer."""
    def worse(values) -> float:
        """The larger deviation; infinite when either is NaN (Python's max would drop it)."""
        values = [float(v) for v in values]
        return math.inf if any(math.isnan(v) for v in values) else max(values)

    fmu_worst = worse(fmu_accuracy)

    def worst(row: dict) -> float:
        return worse((row["max_rel_dev_rms"], row["max_rel_dev_min_film"]))

    good = [r for r in peers if worst(r) <= fmu_worst and math.isfinite(fmu_worst)]
    if good:
        return min(good, key=lambda r: r["wall_s"]), True
    return min(peers, key=worst), False

def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fmu", type=Path, default=bench_fmu.DEFAULT_FMU)
    p.add_argument("--settle", type=float, default=0.05)
    p.add_argument("--window", type=float, default=0.05)
    p.add_argument("--method", default="LSODA", choices=["LSODA", "Radau", "BDF"])
    p.add_argument("--tolerances", default="1e-8,1e-9,1e-10",
                   help="peer absolute tolerances [m of gap], comma-separated")
    p.add_argument("--repeats", type=int, default=5,
                   help="FMU runs before the first and after every peer run (median)")
    p.add_argument("--peer-repeats", type=int, default=3,
                   help="runs of the peer at each tolerance, each between two sets of FMU "
                        "runs; the ratio is the median of the runs' ratios")
    p.add_argument("--json", type=Path)
    p.add_argument("--cli", type=Path, default=CLI,
                   help="the idle-rattle binary whose `inspect` the peer's geometry is checked "
                        "against (default target/release/idle-rattle)")
    args = p.parse_args(argv)
    if args.repeats < 1 or args.peer_repeats < 1:
        p.error(f"--repeats {args.repeats} and --peer-repeats {args.peer_repeats}: each must be "
                "at least 1")

    g = Gearbox()
    g.check_against_cli(args.cli)
    fmu = bench_fmu.Fmu(args.fmu)
    reference = bench_fmu.reference_run(fmu, args.settle, args.window)
    label = "FMU production (defaults), 1e-4 s, raw loop"

    def fmu_bracket() -> list:
        """`repeats` FMU runs, taken before the first peer run and after every peer run, so
        that each peer run is compared with FMU runs made just before and just after it: the
        shared host's speed drifts by up to 2× within minutes (docs/performance.md, session
        21), and a ratio of runs minutes apart measures that drift as much as the code."""
        return bench_fmu.median_run(fmu, 1e-4, args.settle, args.window, args.repeats,
                                    label=label, loop="raw")[1]

    brackets = [fmu_bracket()]
    peer_rows = []
    for tol in (float(x) for x in args.tolerances.split(",")):
        # Each peer run against the FMU runs just before and just after it; the row's ratio
        # is the median of those ratios, so one burst of load on the shared host during one
        # run (session 31: the FMU runs around one peer run at 1.6 times their usual time)
        # moves one ratio, not the figure.
        walls, besides, ratios, deviations_seen = [], [], [], []
        for _ in range(args.peer_repeats):
            wall, rms, min_film, evals = run_peer(g, args.settle, args.window, args.method, tol)
            brackets.append(fmu_bracket())
            beside = statistics.median(r.wall for r in brackets[-2] + brackets[-1])
            walls.append(wall)
            besides.append(beside)
            ratios.append(wall / beside)
            deviations_seen.append(bench_fmu.accuracy(rms, min_film, reference))
        # LSODA is deterministic, so the runs agree; the worst of them is the one reported.
        d_rms = max(d[0] for d in deviations_seen)
        d_min = max(d[1] for d in deviations_seen)
        wall = statistics.median(walls)
        peer_rows.append({"case": f"SciPy peer {args.method}, atol {tol:g} m", "wall_s": wall,
                          "wall_s_runs": walls,
                          "ms_per_simulated_second": wall / (args.settle + args.window) * 1e3,
                          "evaluations": evals, "max_rel_dev_rms": d_rms,
                          "max_rel_dev_min_film": d_min,
                          "fmu_wall_s_beside": statistics.median(besides),
                          "fmu_wall_s_beside_runs": besides, "ratios": ratios,
                          "ratio": statistics.median(ratios)})
    fmu_runs = sorted((r for b in brackets for r in b), key=lambda r: r.wall)
    fmu_run = fmu_runs[len(fmu_runs) // 2]
    fmu_rms, fmu_min = fmu_run.window()
    fmu_acc = bench_fmu.accuracy(fmu_rms, fmu_min, reference)
    rows = [{"case": fmu_run.label, "wall_s": fmu_run.wall,
             "ms_per_simulated_second": fmu_run.ms_per_simulated_second,
             "wall_s_all": [r.wall for r in fmu_runs],
             "max_rel_dev_rms": fmu_acc[0], "max_rel_dev_min_film": fmu_acc[1]}] + peer_rows
    chosen, good = choose_peer(fmu_acc, rows[1:])
    ratio = chosen["ratio"]
    print(f"# machine: {bench_fmu.machine()}")
    print(f"# case: 11-DOF idle, reference transaxle, 810 rpm, 39.4 °C; {args.settle} s settle"
          f" + {args.window} s window; the peer {args.peer_repeats} times at each tolerance,"
          f" the FMU {args.repeats} times before the"
          f" first and after every peer run ({len(fmu_runs)} runs: median"
          f" {fmu_run.wall:.4f} s, range {fmu_runs[0].wall:.4f}–{fmu_runs[-1].wall:.4f} s);"
          f" reference = FMU production tol {bench_fmu.REFERENCE_TOLERANCE:g} m")
    print(f"{'case':<48} {'wall s':>8} {'ms/sim-s':>10} {'max dRMS':>9} {'max dmin h':>10}")
    for r in rows:
        print(f"{r['case']:<48} {r['wall_s']:>8.3f} {r['ms_per_simulated_second']:>10.1f} "
              f"{100 * r['max_rel_dev_rms']:>8.3f}% {100 * r['max_rel_dev_min_film']:>9.3f}%")
    qualifier = ("at equal or better worst-case accuracy" if good
                 else "(NO peer run reached the FMU's worst-case accuracy)")
    print(f"FMU / peer speed ratio {qualifier}: {ratio:.0f}x (peer: {chosen['case']}, median"
          f" of {len(chosen['ratios'])} runs' ratios"
          f" {', '.join(f'{r:.0f}' for r in chosen['ratios'])}, each against the median of"
          f" the {2 * args.repeats} FMU runs just before and after it)")
    if args.json:
        args.json.write_text(json.dumps({"machine": bench_fmu.machine(), "settle_s": args.settle,
                                         "window_s": args.window, "rows": rows,
                                         "ratio": ratio, "ratio_case": chosen["case"],
                                         "equal_or_better_accuracy": bool(good)}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
