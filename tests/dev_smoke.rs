use idle_rattle::excitation::IdleExcitation;
use idle_rattle::simulation::*;

fn run(cfg: Config, settle: f64, dur: f64, dt: f64) -> (Vec<[f64; 7]>, Vec<[f64; 7]>, [f64;7], [f64;7], [f64;7],[f64;7], [u64;7]) {
    let x = IdleExcitation::thesis_case_1();
    let mut sim = Simulation::new(cfg).unwrap();
    sim.initialize(0.0, &x.at(0.0)).unwrap();
    let n = ((settle + dur) / dt).round() as usize;
    let ns = (settle / dt).round() as usize;
    let t0 = std::time::Instant::now();
    let mut subs = 0;
    let mut acc = vec![];
    let mut films = vec![];
    let mut minh = [1.0f64; 7];
    let mut minc = [1.0f64; 7];
    let mut rr = [0.0f64; 7];
    let mut srr = [0.0f64; 7];
    for k in 0..n {
        let t = k as f64 * dt;
        sim.advance((k + 1) as f64 * dt, &x.at(t)).unwrap();
        subs += sim.stats().accepted;
        if k >= ns {
            let o = sim.outputs();
            acc.push(o.wheel_acceleration);
            films.push(o.drive_film);
            for i in 0..7 { minh[i] = minh[i].min(o.min_drive_film[i]); minc[i] = minc[i].min(o.min_coast_film[i]); rr[i] = rr[i].max(o.rattle_ratio[i]); srr[i]=srr[i].max(o.squeeze_to_roll[i]); }
        }
    }
    eprintln!("wall {:?} substeps {}", t0.elapsed(), subs);
    (acc, films, minh, minc, rr, srr, sim.outputs().impacts)
}

fn rms(a: &[[f64; 7]]) -> [f64; 7] {
    let mut r = [0.0; 7];
    for row in a { for i in 0..7 { r[i] += row[i] * row[i]; } }
    for i in 0..7 { r[i] = (r[i] / a.len() as f64).sqrt(); }
    r
}

#[test]
fn smoke_full() {
    let mut cfg = Config::reference().unwrap();
    cfg.solver.max_step = std::env::var("MAXSTEP").map(|v| v.parse().unwrap()).unwrap_or(2e-5);
    cfg.solver.tolerance = std::env::var("TOL").map(|v| v.parse().unwrap()).unwrap_or(1e-9);
    let (acc, _f, minh, minc, rr, srr, imp) = run(cfg.clone(), 0.2, 0.5, 1e-4);
    eprintln!("prod rms {:?}\n minh {:?}\n minc {:?}\n rr {:?}\n srr {:?}\n imp {:?}", rms(&acc), minh.map(|h| h*1e6), minc.map(|h| h*1e6), rr, srr, imp);
    if std::env::var("NOTHESIS").is_ok() { return; }
    let mut c2 = cfg.clone();
    c2.solver.method = SolverMethod::ThesisFixed;
    c2.solver.tolerance = 1e-12;
    let (acc, _f, minh, _minc, rr, _srr, imp) = run(c2, 0.2, 0.5, 1e-4);
    eprintln!("thesis rms {:?}\n minh {:?}\n rr {:?} imp {:?}", rms(&acc), minh.map(|h| h*1e6), rr, imp);
}
