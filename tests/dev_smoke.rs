use idle_rattle::excitation::IdleExcitation;
use idle_rattle::simulation::*;

fn run(cfg: Config, dur: f64, dt: f64) -> Simulation {
    let x = IdleExcitation::thesis_case_1();
    let mut sim = Simulation::new(cfg).unwrap();
    sim.initialize(0.0, &x.at(0.0)).unwrap();
    let n = (dur / dt).round() as usize;
    let t0 = std::time::Instant::now();
    let mut subs = 0;
    for k in 0..n {
        let t = k as f64 * dt;
        sim.advance((k + 1) as f64 * dt, &x.at(t)).unwrap();
        subs += sim.stats().accepted;
        if k % (n / 10).max(1) == 0 {
            let o = sim.outputs();
            eprintln!(
                "t={:.4} hd={:?}",
                o.time,
                o.drive_film
                    .iter()
                    .map(|h| (h * 1e7).round() / 10.0)
                    .collect::<Vec<_>>()
            );
        }
    }
    eprintln!("wall {:?} substeps {}", t0.elapsed(), subs);
    sim
}

#[test]
fn smoke_full() {
    let cfg = Config::reference().unwrap();
    let sim = run(cfg, 0.05, 1e-4);
    let o = sim.outputs();
    eprintln!("{:#?}", o);
}
