//! IdleRattle: the lubricated idle-gear-rattle model of a seven-speed front-wheel-drive
//! manual transaxle (the tribo-dynamic model of chapters 3–4 of the thesis, see README), as a
//! Rust library and an FMI 2.0 co-simulation FMU.
//!
//! Layout (mirrors the thesis):
//! - [`transmission`]: the TOML data model and its validation;
//! - [`physics`]: mesh geometry (3.3), kinematics and films (3.4–3.5), drag and friction (3.6),
//!   bearings (4.4), lubricant, equations of motion (4.1–4.15);
//! - [`solver`]: Newmark substepping (3.7) in thesis and production modes;
//! - [`eigen`]: the linearised 12-DOF eigen-analysis (4.5);
//! - [`isa`]: which compiled copy (portable, AVX2, AVX-512) of the hot loops runs;
//! - [`metrics`]: rattle ratio, squeeze-to-roll ratio, impacts;
//! - [`convergence`]: one case of a study checked against a converged run of it;
//! - [`simulation`]: the plain API that the FMI layer and the CLI use;
//! - [`fmi2`]: the FMI 2.0 co-simulation layer (ABI, state machine, logging, variables).

pub mod convergence;
pub mod eigen;
pub mod error;
pub mod excitation;
pub mod fmi2;
pub mod isa;
pub mod metrics;
pub mod physics;
pub mod simulation;
pub mod solver;
pub mod transmission;

pub use error::{Error, SolverError};
pub use simulation::{Config, Inputs, Outputs, Simulation};

/// Helpers shared by the unit tests.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::isa::Isa;

    /// The bit-for-bit tests compare each SIMD copy of a loop with the portable one. On a CPU
    /// without the copy's instruction set both calls would take a narrower path: say so and
    /// return false (the caller skips that comparison). AVX2 is required under CI (`CI` set),
    /// whose machines have it; AVX-512 is not (some of them lack it).
    pub(crate) fn expect_isa(isa: Isa) -> bool {
        if isa.available() {
            return true;
        }
        assert!(
            isa != Isa::Avx2 || std::env::var_os("CI").is_none(),
            "no AVX2 on this CPU: the AVX2 copy is not exercised"
        );
        eprintln!("note: no {isa:?} on this CPU; that copy is not compared here");
        false
    }
}
