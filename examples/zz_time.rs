//! Scratch timing tool (not committed): zz_time thesis|prod span reps
use idle_rattle::excitation::IdleExcitation;
use idle_rattle::simulation::{Config, SolverMethod};
use idle_rattle::Simulation;
use std::time::Instant;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mode = a.get(1).map(|s| s.as_str()).unwrap_or("prod");
    let span: f64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.05);
    let reps: usize = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(3);
    let mut cfg = Config::reference().unwrap();
    if let Some(m) = std::env::var("ZZ_MAXSTEP")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        cfg.solver.max_step = m;
    }
    if let Some(m) = std::env::var("ZZ_TOL").ok().and_then(|s| s.parse().ok()) {
        cfg.solver.tolerance = m;
    }
    if mode == "plain" {
        cfg.solver.jump_correction = false;
    }
    if mode == "thesis" {
        cfg.solver.method = SolverMethod::ThesisFixed;
        cfg.solver.fixed_step = 1e-6;
    }
    let x = IdleExcitation::thesis_case_1();
    let h: f64 = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(1e-4);
    let mut times = vec![];
    let mut check = 0.0;
    let mut counts = [0u64; 4];
    for _ in 0..reps {
        let mut sim = Simulation::new(cfg.clone()).unwrap();
        sim.initialize(0.0, &x.at(0.0)).unwrap();
        let n = (span / h).round() as usize;
        let t0 = Instant::now();
        for k in 0..n {
            let t = k as f64 * h;
            sim.advance((k + 1) as f64 * h, &x.at(t)).unwrap();
            let st = sim.stats();
            counts[0] += st.accepted;
            counts[1] += st.evaluations;
            counts[2] += st.factorizations;
            counts[3] += st.rejected;
        }
        times.push(t0.elapsed().as_secs_f64() / span * 1e3);
        check = sim.state().q[0];
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = counts[0] as f64;
    println!(
        "{mode} median {:.3} ms/s min {:.3} (q0 {check:e}) substeps/s {:.0} eval {:.3} lu {:.3} rej {:.4}",
        times[reps / 2],
        times[0],
        n / span / reps as f64,
        counts[1] as f64 / n,
        counts[2] as f64 / n,
        counts[3] as f64 / n
    );
}
