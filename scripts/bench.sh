#!/usr/bin/env bash
# The performance benchmark of issue 5, in one run, printed as one table:
#   1. cargo bench --bench hot_path   (criterion: one evaluation, one substep per mode, wall
#                                      time per simulated second per mode)
#   2. cargo bench --bench accuracy   (wall time per simulated second with the accuracy of
#                                      each mode against a converged reference)
#   3. the FMU through fmpy           (scripts/bench_fmu.py: 1e-4 s and 1e-3 s communication
#                                      steps, share of the time outside fmi2DoStep, accuracy)
#      and through a compiled master  (cargo bench --bench fmu_master: the same loop from Rust
#                                      with the `fmi` importer crate, which separates the FMU's
#                                      own cost outside doStep from Python's)
#   4. the SciPy peer                 (scripts/scipy_peer.py: same equations with solve_ivp,
#                                      accuracy against the same reference, FMU/peer ratio)
# Every timing is a median of several runs; the machine (nproc, lscpu) and its load are
# printed with the table. Results also go to target/bench/*.json.
#
# Use: bash scripts/bench.sh            (about 5–8 minutes on 2 cores, with the builds)
#      BENCH_QUICK=1 bash scripts/bench.sh   (shorter windows, fewer repeats: a smoke run)
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${ROOT}"
TARGET_DIR="${CARGO_TARGET_DIR:-${ROOT}/target}"
OUT="${TARGET_DIR}/bench"
mkdir -p "${OUT}"
PYTHON="${IDLE_RATTLE_PYTHON:-${ROOT}/.venv/bin/python}"
[[ -x "${PYTHON}" ]] || { echo "bench: no Python venv at ${PYTHON} (run scripts/setup.sh)" >&2; exit 1; }

if [[ "${BENCH_QUICK:-0}" == 1 ]]; then
    ACC_ARGS=(--quick --repeats 1); FMU_ARGS=(--settle 0.05 --window 0.1 --repeats 1)
    MASTER_ARGS=(--quick --repeats 1)
    PEER_ARGS=(--settle 0.01 --window 0.01 --tolerances 1e-9 --repeats 1)
else
    ACC_ARGS=(--repeats 3); FMU_ARGS=(--settle 0.2 --window 0.5 --repeats 5)
    MASTER_ARGS=(--repeats 5)
    PEER_ARGS=(--settle 0.05 --window 0.05 --tolerances 1e-8,1e-9,1e-10 --repeats 5)
fi

phase() { printf '\n==> bench: %s\n' "$*" >&2; }

phase "machine"
{
    echo "nproc: $(nproc)"
    lscpu | grep -E '^(Model name|CPU\(s\)|Thread\(s\) per core|CPU max MHz|L2 cache|L3 cache)' || true
    echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "rustc: $(rustc --version)"
    echo "git: $(git rev-parse --short HEAD 2>/dev/null || echo '?')$(git diff --quiet 2>/dev/null || echo ' (with uncommitted changes)')"
} | tee "${OUT}/machine.txt" >&2

phase "criterion (cargo bench --bench hot_path)"
cargo bench --bench hot_path >&2

phase "short samples (cargo bench --bench substep_timing)"
# The substep again as the low percentiles of many short samples (robust to bursts of load
# from elsewhere), and the core's clock under load (a chain of dependent additions).
: > "${OUT}/substep_timing.txt"
for mode in production thesis; do
    cargo bench --bench substep_timing -- "${mode}" | tee -a "${OUT}/substep_timing.txt" >&2
done

phase "accuracy (cargo bench --bench accuracy)"
cargo bench --bench accuracy -- "${ACC_ARGS[@]}" --json "${OUT}/accuracy.json" >&2

phase "FMU (cargo run --release -p fmu-build)"
cargo run --release -p fmu-build >&2
FMU="${IDLE_RATTLE_FMU:-${TARGET_DIR}/fmu/IdleRattle.fmu}"

phase "FMU through a compiled master (cargo bench --bench fmu_master)"
IDLE_RATTLE_FMU="${FMU}" cargo bench --bench fmu_master -- "${MASTER_ARGS[@]}" --json "${OUT}/fmu_master.json" >&2

phase "FMU through fmpy (scripts/bench_fmu.py)"
"${PYTHON}" scripts/bench_fmu.py --fmu "${FMU}" "${FMU_ARGS[@]}" --json "${OUT}/fmu.json" >&2

phase "SciPy peer (scripts/scipy_peer.py)"
"${PYTHON}" scripts/scipy_peer.py --fmu "${FMU}" "${PEER_ARGS[@]}" --json "${OUT}/peer.json" >&2

echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "${OUT}/machine.txt"

phase "table"
"${PYTHON}" - "${OUT}" "${TARGET_DIR}/criterion" <<'EOF'
import json, sys
from pathlib import Path

out, criterion = Path(sys.argv[1]), Path(sys.argv[2])

def crit(name):
    """Median [ns] of a criterion benchmark, e.g. 'evaluate/force_only_11dof'."""
    try:
        est = json.loads((criterion / name / "new" / "estimates.json").read_text())
        return est["median"]["point_estimate"]
    except (OSError, KeyError, ValueError):
        return float("nan")

fmu = json.loads((out / "fmu.json").read_text())
master = json.loads((out / "fmu_master.json").read_text())
peer = json.loads((out / "peer.json").read_text())

def pct(x):
    return f"{100 * x:.2f} %"

accuracy_rows = json.loads((out / "accuracy.json").read_text())

def mode_accuracy(prefix):
    """The accuracy bench's deviations of the same configuration (criterion times it
    settled; the accuracy bench runs it in this same bench.sh run)."""
    for r in accuracy_rows:
        if r["case"].startswith(prefix):
            return (f"ΔRMS {pct(r['max_rel_dev_rms'])}, Δmin h {pct(r['max_rel_dev_min_film'])} "
                    "(same configuration, accuracy bench)")
    return "accuracy: see the accuracy bench"

production_accuracy = mode_accuracy("production (default")
thesis_accuracy = mode_accuracy("thesis mode, h = 1 µs")
rows = []
rows.append(("One force + Jacobian evaluation, 11 DOF", f"{crit('evaluate/force_and_jacobian_11dof'):.0f} ns", "", "cargo bench --bench hot_path"))
rows.append(("One force evaluation, 11 DOF", f"{crit('evaluate/force_only_11dof'):.0f} ns", "", "cargo bench --bench hot_path"))
rows.append(("One force evaluation at the same time (Newton iterate)", f"{crit('evaluate/force_only_11dof_same_time'):.0f} ns", "", "cargo bench --bench hot_path"))
rows.append(("One substep, production mode", f"{crit('substep/production'):.0f} ns", production_accuracy, "cargo bench --bench hot_path"))
rows.append(("One substep, thesis mode (1 µs)", f"{crit('substep/thesis_1us'):.0f} ns", "target ≤ 200 ns; " + thesis_accuracy, "cargo bench --bench hot_path"))
timing = {}
for line in (out / "substep_timing.txt").read_text().splitlines():
    fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
    timing[fields["mode"]] = fields
for mode, label, acc in (("production", "production mode", production_accuracy),
                         ("thesis", "thesis mode (1 µs)", thesis_accuracy)):
    t = timing.get(mode)
    if t:
        rows.append((f"One substep, {label}, {t['samples']} short samples: min / 10th percentile / median",
                     f"{float(t['min']):.0f} / {float(t['p10']):.0f} / {float(t['median']):.0f} ns",
                     f"core clock under load {t['clock']} GHz; " + acc,
                     "cargo bench --bench substep_timing"))
rows.append(("Production mode, per simulated second", f"{crit('per_simulated_second/production') / 1e6:.1f} ms", "target ≤ 20 ms; " + production_accuracy, "cargo bench --bench hot_path"))
rows.append(("Thesis mode 1 µs, per simulated second", f"{crit('per_simulated_second/thesis_1us') / 1e6:.0f} ms", thesis_accuracy, "cargo bench --bench hot_path"))
for r in accuracy_rows:
    rows.append((f"Library: {r['case']}", f"{r['ms_per_simulated_second']:.1f} ms/s",
                 f"ΔRMS {pct(r['max_rel_dev_rms'])}, Δmin h {pct(r['max_rel_dev_min_film'])}",
                 "cargo bench --bench accuracy"))
for r in fmu["results"]:
    rows.append((f"FMU via fmpy: {r['case'].removeprefix('FMU, ')}",
                 f"{r['ms_per_simulated_second']:.1f} ms/s",
                 f"outside doStep {pct(r['outside_do_step_share'])}; ΔRMS {pct(r['max_rel_dev_rms'])}, Δmin h {pct(r['max_rel_dev_min_film'])}",
                 "scripts/bench_fmu.py"))
c = fmu.get("python_side_costs")
if c:
    rows.append(("Python side of one FMU step, raw loop (set + get + timer + copy)",
                 f"{c['raw_step_overhead_us']:.2f} µs",
                 f"ctypes fmi2SetReal {c['raw_set_real_us']:.2f} µs, fmi2GetReal {c['raw_get_real_us']:.2f} µs; fmpy's setReal {c['fmpy_set_real_us']:.2f} µs, getReal {c['fmpy_get_real_us']:.2f} µs",
                 "scripts/bench_fmu.py"))
for r in master["results"]:
    rows.append((f"FMU via compiled master (fmi crate): {r['step']:g} s steps",
                 f"{r['ms_per_simulated_second']:.1f} ms/s",
                 f"outside doStep {pct(r['outside_do_step_share'])} (setReal+getReal {r['set_get_us']:.2f} µs/step); ΔRMS {pct(r['max_rel_dev_rms'])}, Δmin h {pct(r['max_rel_dev_min_film'])}",
                 "cargo bench --bench fmu_master"))
for r in peer["rows"]:
    spread = ""
    if r.get("wall_s_all"):  # the FMU, run before the first and after every peer run
        spread = (f"; {len(r['wall_s_all'])} runs between the peer's, "
                  f"{min(r['wall_s_all']):.4f}–{max(r['wall_s_all']):.4f} s")
    elif "ratio" in r:
        spread = f"; {r['ratio']:.0f}× the FMU runs beside it ({r['fmu_wall_s_beside']:.4f} s)"
    rows.append((f"Peer comparison: {r['case']}", f"{r['wall_s']:.3f} s ({r['ms_per_simulated_second']:.0f} ms/s)",
                 f"ΔRMS {pct(r['max_rel_dev_rms'])}, Δmin h {pct(r['max_rel_dev_min_film'])}{spread}",
                 "scripts/scipy_peer.py"))
rows.append(("FMU / SciPy peer speed ratio", f"{peer['ratio']:.0f}×",
             ("at equal or better accuracy" if peer["equal_or_better_accuracy"] else "peer NOT as accurate") + f" ({peer['ratio_case']})",
             "scripts/scipy_peer.py"))

w = [max(len(r[i]) for r in rows) for i in range(4)]
head = ("quantity", "median", "accuracy / target", "command")
w = [max(a, len(b)) for a, b in zip(w, head)]
print((out / "machine.txt").read_text().strip())
print(f"FMU/fmpy: {fmu['settle_s']} s settle + {fmu['window_s']} s window, median of {fmu['repeats']}; "
      f"peer: {peer['settle_s']} s + {peer['window_s']} s. Accuracy = largest relative deviation over the "
      "7 pairs from a converged reference (production mode, tolerance 1e-11 m, max_step 2e-6 s).")
print("| " + " | ".join(h.ljust(n) for h, n in zip(head, w)) + " |")
print("|" + "|".join("-" * (n + 2) for n in w) + "|")
for r in rows:
    print("| " + " | ".join(c.ljust(n) for c, n in zip(r, w)) + " |")
EOF
