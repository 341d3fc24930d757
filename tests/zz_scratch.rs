use idle_rattle::excitation::{EngineOrder, IdleExcitation};
use idle_rattle::simulation::{Config, Inputs, Simulation};
fn go(name: &str, f: &dyn Fn(f64) -> Inputs, until: f64, h: f64) {
    let mut sim = match Simulation::new(Config::reference().unwrap()) {
        Ok(s) => s,
        Err(e) => {
            println!("{name}: new: {e}");
            return;
        }
    };
    if let Err(e) = sim.initialize(0.0, &f(0.0)) {
        println!("{name}: init: {e}");
        return;
    }
    let t0 = std::time::Instant::now();
    let n = (until / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        if let Err(e) = sim.advance(t + h, &f(t)) {
            println!("{name}: t={t}: {e}");
            return;
        }
    }
    println!(
        "{name}: OK {until} s in {:.3} s, warnings {:?}",
        t0.elapsed().as_secs_f64(),
        sim.warnings().len()
    );
}
#[test]
fn scratch() {
    for rpm in [3000.0, 6000.0] {
        for temp in [-30.0, 20.0, 100.0] {
            let w = rpm * std::f64::consts::PI / 30.0;
            let x = IdleExcitation {
                mean_speed: w,
                orders: vec![EngineOrder {
                    order: 2.0,
                    amplitude: 2000.0,
                    phase: 0.0,
                }],
                oil_temperature: temp,
            };
            go(&format!("{rpm} rpm {temp} C"), &|t| x.at(t), 0.2, 1e-4);
        }
    }
    // run-up 800 -> 6000 rpm in 2 s, 2nd order 1000 rad/s2
    let w0 = 800.0 * std::f64::consts::PI / 30.0;
    let w1 = 6000.0 * std::f64::consts::PI / 30.0;
    let al = (w1 - w0) / 2.0;
    go(
        "runup 800-6000 rpm in 2 s",
        &|t| Inputs {
            angle: w0 * t + 0.5 * al * t * t,
            speed: w0 + al * t,
            acceleration: al,
            jerk: 0.0,
            oil_temperature: 60.0,
        },
        2.0,
        1e-4,
    );
    for temp in [-40.0, -35.0, 140.0, 150.0] {
        let x = IdleExcitation::new(810.0, temp);
        go(&format!("idle {temp} C"), &|t| x.at(t), 0.1, 1e-4);
    }
}
