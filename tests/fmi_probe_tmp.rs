use idle_rattle::simulation::*;
fn run(label: &str, f: impl Fn(&mut Config), inputs: Inputs, n: usize, h: f64) {
    let mut c = Config::reference().unwrap();
    f(&mut c);
    let t0 = std::time::Instant::now();
    let mut s = match Simulation::new(c) { Ok(s) => s, Err(e) => { println!("{label}: new {e}"); return } };
    if let Err(e) = s.initialize(0.0, &inputs) { println!("{label}: init {e}"); return }
    let fr = s.natural_frequencies(&inputs).map(|f| f[0]);
    let t1 = t0.elapsed();
    let mut subs = 0;
    for k in 1..=n {
        let mut inp = inputs; inp.angle = inputs.speed * (k - 1) as f64 * h; if let Err(e) = s.advance(k as f64 * h, &inp) { println!("{label}: step {k}: {e}"); return }
        subs += s.outputs().substeps;
    }
    println!("{label}: init {:?} {n} steps of {h} in {:?} substeps {subs} f0 {:?} film {:e}", t1, t0.elapsed() - t1, fr, s.outputs().drive_film[1]);
}
#[test]
fn probe() {
    let i = Inputs::default();
    run("full", |_| {}, i, 20, 1e-4);
    run("torsional", |c| c.variant = Variant::Torsional, i, 20, 1e-4);
    for p in 0..7 { run(&format!("1dof{p}"), |c| c.variant = Variant::SinglePair(p), i, 20, 1e-4); }
    run("full thesis film", |c| c.film = FilmOptions::thesis(), i, 20, 1e-4);
    run("full fraction", |c| c.initial.drive_film_fraction = Some(0.5), i, 20, 1e-4);
    run("full fixed", |c| c.solver.method = SolverMethod::ThesisFixed, i, 20, 1e-4);
    run("1dof4 tol", |c| { c.variant = Variant::SinglePair(4); c.solver.tolerance = 1e-15 }, i, 20, 1e-4);
    run("1dof4 1s", |c| { c.variant = Variant::SinglePair(4) }, i, 1, 1.0);
}
