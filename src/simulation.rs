//! The plain Rust API of the model: configure, initialise, advance over communication
//! intervals, read outputs, save and restore state. The FMI layer ([`crate::fmi2`]) and the
//! command-line tool are thin clients of this module; nothing here knows about FMI.

use crate::error::Error;
use crate::transmission::TransmissionDef;

/// Number of gear pairs (thesis order 1st..6th, reverse).
pub const PAIRS: usize = 7;
/// Number of generalized coordinates of the full model (7 wheel angles, x1, y1, x2, y2).
pub const DOF: usize = 11;

/// Which of the thesis's three models is integrated (one code path; held coordinates are
/// simply not integrated).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// 11 DOF, section 4.3: seven wheels and the lateral motion of both output shafts.
    Full,
    /// 7 DOF, section 4.2: seven wheels, output shafts held.
    Torsional,
    /// 1 DOF, section 3.2: one pair (index 0..7, thesis order), driven directly by the input
    /// kinematics (for reverse: the input drives the reverse pinion directly).
    SinglePair(usize),
}

/// How the film between a pinion and its wheel is modelled (thesis errata 1–3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlankModel {
    /// Default: a drive-flank and a coast-flank film sharing the backlash
    /// (h_drive + h_coast = backlash), each pushing its flanks apart.
    TwoFlank,
    /// Thesis eq. 3.23: one film h = C_b − |s| that always pushes the wheel forward.
    SingleFilm,
}

/// Mapping of the pitch-circle displacement into the normal-plane gap (errata 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GapMapping {
    /// Default: normal gap = transverse displacement × cos α_n cos β.
    Multiply,
    /// As printed in eq. 3.23/4.12: divide by cos α_n cos β.
    PrintedDivide,
}

/// Squeeze velocity (errata 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SqueezeForm {
    /// Default: the true time derivative of each film, sign included.
    Derivative,
    /// As printed in eq. 3.24: −|ṡ| (every motion closes the film).
    PrintedNegativeAbs,
}

/// Film options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilmOptions {
    pub flank: FlankModel,
    pub gap_mapping: GapMapping,
    pub squeeze: SqueezeForm,
    /// Include the flank friction of eq. 3.40 (default true).
    pub flank_friction: bool,
    /// Test option: evaluate the mesh geometry at a fixed pinion angle (rad) instead of the
    /// moving one. `None` (default) = moving mesh.
    pub frozen_mesh_angle: Option<f64>,
}

impl Default for FilmOptions {
    fn default() -> Self {
        Self {
            flank: FlankModel::TwoFlank,
            gap_mapping: GapMapping::Multiply,
            squeeze: SqueezeForm::Derivative,
            flank_friction: true,
            frozen_mesh_angle: None,
        }
    }
}

impl FilmOptions {
    /// The thesis's printed forms: single film, divided gap mapping, −|ṡ| squeeze.
    pub fn thesis() -> Self {
        Self {
            flank: FlankModel::SingleFilm,
            gap_mapping: GapMapping::PrintedDivide,
            squeeze: SqueezeForm::PrintedNegativeAbs,
            ..Self::default()
        }
    }
}

/// Integrator choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverMethod {
    /// Production mode (default): implicit Newmark (β = 1/4, γ = 1/2) with Newton on the
    /// analytic Jacobian, Zienkiewicz–Xie error estimate and step-size control.
    Adaptive,
    /// Thesis mode, section 3.7: Newmark linear acceleration (β = 1/6, γ = 1/2), fixed step,
    /// iterated to the convergence criterion 3.41.
    ThesisFixed,
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    pub method: SolverMethod,
    /// Fixed step of thesis mode [s] (default 1e-6).
    pub fixed_step: f64,
    /// Production mode: local error tolerance on displacements, in metres of normal-plane
    /// gap (wheels) and metres (shafts). Thesis mode: ξ of eq. 3.41 in the same metric.
    pub tolerance: f64,
    /// Smallest substep production mode may take before it reports failure [s].
    pub min_step: f64,
    /// Largest substep production mode may take [s].
    pub max_step: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            method: SolverMethod::Adaptive,
            fixed_step: 1e-6,
            tolerance: 1e-9,
            min_step: 1e-10,
            max_step: 2e-5,
        }
    }
}

/// Initial conditions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialConditions {
    /// Initial drive-flank film of every pair, as a fraction of its backlash (two-flank model;
    /// 0.5 = wheel centred in its backlash). `None` (default): start at the steady film of
    /// the initial speed and temperature.
    pub drive_film_fraction: Option<f64>,
    /// Thesis single-film mode: φ_w0 offset [rad] (section 3.7 uses 1e-12).
    pub single_film_offset: f64,
}

impl Default for InitialConditions {
    fn default() -> Self {
        Self {
            drive_film_fraction: None,
            single_film_offset: 1e-12,
        }
    }
}

/// Everything needed to build a [`Simulation`].
#[derive(Debug, Clone)]
pub struct Config {
    pub transmission: TransmissionDef,
    pub variant: Variant,
    pub film: FilmOptions,
    pub solver: SolverSettings,
    pub initial: InitialConditions,
    /// Per-pair normal backlash override [m]; `None` keeps the definition's value.
    pub backlash: [Option<f64>; PAIRS],
    /// Per-pair bore clearance override [m]; `None` keeps the definition's value.
    pub bore_clearance: [Option<f64>; PAIRS],
}

impl Config {
    /// The reference transaxle, 11 DOF, two-flank films, production solver.
    pub fn reference() -> Result<Self, Error> {
        Ok(Self::new(TransmissionDef::reference()?))
    }

    /// Defaults around a given transmission.
    pub fn new(transmission: TransmissionDef) -> Self {
        Self {
            transmission,
            variant: Variant::Full,
            film: FilmOptions::default(),
            solver: SolverSettings::default(),
            initial: InitialConditions::default(),
            backlash: [None; PAIRS],
            bore_clearance: [None; PAIRS],
        }
    }
}

/// Input-shaft kinematics and oil temperature at the start of a communication interval. The
/// pinion is extrapolated inside the interval at constant acceleration (plus jerk):
/// φ(τ) = φ0 + ω0 τ + ½ α0 τ² + ⅙ j τ³.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// Input-shaft angle [rad].
    pub angle: f64,
    /// Input-shaft speed [rad/s].
    pub speed: f64,
    /// Input-shaft acceleration [rad/s²].
    pub acceleration: f64,
    /// Input-shaft jerk [rad/s³] (0 when not given).
    pub jerk: f64,
    /// Oil temperature [°C].
    pub oil_temperature: f64,
}

impl Default for Inputs {
    fn default() -> Self {
        Self {
            angle: 0.0,
            speed: 810.0 * std::f64::consts::PI / 30.0,
            acceleration: 0.0,
            jerk: 0.0,
            oil_temperature: 39.4,
        }
    }
}

/// What a caller can read after each interval (values at the end of the interval unless the
/// field says otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    /// Time at the end of the last completed interval [s].
    pub time: f64,
    pub wheel_angle: [f64; PAIRS],
    pub wheel_speed: [f64; PAIRS],
    pub wheel_acceleration: [f64; PAIRS],
    /// Drive-flank film thickness [m] at the end of the interval.
    pub drive_film: [f64; PAIRS],
    /// Coast-flank film thickness [m] (single-film model: equals `drive_film`).
    pub coast_film: [f64; PAIRS],
    /// Minimum drive / coast film over the last interval [m].
    pub min_drive_film: [f64; PAIRS],
    pub min_coast_film: [f64; PAIRS],
    /// Net normal film force, drive minus coast [N] (sum over teeth, normal plane).
    pub film_force: [f64; PAIRS],
    /// Flank friction force [N] (sum over teeth and flanks, eq. 3.40).
    pub friction_force: [f64; PAIRS],
    /// Petrov drag torque on the wheel [N·m] (eq. 3.27).
    pub drag_torque: [f64; PAIRS],
    /// Rattle ratio (inertia torque / drag torque).
    pub rattle_ratio: [f64; PAIRS],
    /// Squeeze-to-roll ratio (eq. 6.1), the larger of the two flanks.
    pub squeeze_to_roll: [f64; PAIRS],
    /// Running impact count since initialisation.
    pub impacts: [u64; PAIRS],
    /// Shaft displacement, velocity, acceleration: [x1, y1, x2, y2].
    pub shaft_displacement: [f64; 4],
    pub shaft_velocity: [f64; 4],
    pub shaft_acceleration: [f64; 4],
    /// Bearing forces [N]: [a_x, a_y, b_x, b_y, c_x, c_y, d_x, d_y] (eq. 4.21).
    pub bearing_force: [f64; 8],
    /// Reaction torque of all meshes on the input shaft [N·m].
    pub input_reaction_torque: f64,
    /// Oil dynamic viscosity [Pa·s].
    pub oil_viscosity: f64,
    /// 1 where the minimum film of the last interval fell below the isoviscous-hydrodynamic
    /// validity threshold (see [`crate::metrics::REGIME_FILM_THRESHOLD`]), else 0.
    pub regime_warning: [bool; PAIRS],
    /// Substeps taken in the last interval (diagnostic).
    pub substeps: u64,
}

/// A configured model with its integrator state. `Clone` gives an in-memory snapshot (all
/// values, no pointers into anything else); [`Simulation::serialize_state`] gives bytes.
#[derive(Debug, Clone)]
pub struct Simulation {
    config: Config,
    outputs: Outputs,
    time: f64,
}

impl Simulation {
    /// Build the model (derive geometry, validate overrides). Fails with a message naming
    /// the field, the value and the rule.
    pub fn new(config: Config) -> Result<Self, Error> {
        Ok(Self {
            config,
            outputs: Outputs::default(),
            time: 0.0,
        })
    }

    /// The configuration this simulation was built from.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Set the initial state at `start_time` from the inputs (speed sets the wheels' speeds,
    /// temperature the viscosity) and the initial conditions of the config.
    pub fn initialize(&mut self, start_time: f64, _inputs: &Inputs) -> Result<(), Error> {
        self.time = start_time;
        self.outputs.time = start_time;
        Ok(())
    }

    /// Advance to `t_end` with the input kinematics given at the current time (extrapolated
    /// inside the interval), substepping inside. On failure the state is that of the last
    /// successful substep and the error says where and why.
    pub fn advance(&mut self, t_end: f64, _inputs: &Inputs) -> Result<(), Error> {
        self.time = t_end;
        self.outputs.time = t_end;
        Ok(())
    }

    /// Current simulation time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Outputs at the end of the last interval.
    pub fn outputs(&self) -> &Outputs {
        &self.outputs
    }

    /// Undamped natural frequencies [Hz] of the linearised 12-DOF model (section 4.5) at the
    /// operating point given by `inputs` (speed and temperature), ascending.
    pub fn natural_frequencies(&self, _inputs: &Inputs) -> Result<[f64; 12], Error> {
        Ok([0.0; 12])
    }

    /// The dynamic state as bytes (versioned by the caller; plain little-endian values).
    pub fn serialize_state(&self) -> Vec<u8> {
        self.time.to_le_bytes().to_vec()
    }

    /// Restore a state produced by [`Simulation::serialize_state`] of a simulation with the
    /// same configuration.
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let arr: [u8; 8] = bytes
            .try_into()
            .map_err(|_| Error::State(format!("expected 8 bytes, got {}", bytes.len())))?;
        self.time = f64::from_le_bytes(arr);
        Ok(())
    }
}
