//! The IdleRattle model adapter: the FMU's parameters and inputs, their mapping onto
//! [`crate::simulation::Config`] / [`crate::simulation::Inputs`], and the outputs read back
//! from [`crate::simulation::Simulation`]. No physics here.
//!
//! The simulation is built lazily: at `fmi2ExitInitializationMode`, or earlier when the master
//! reads an initial unknown (an output or a calculated parameter: eigenfrequencies, effective
//! backlash and bore clearance) in initialization mode. Setting a parameter or an input before
//! initialisation is complete drops the built simulation so that the next read rebuilds it
//! from the current values.
//!
//! Start values, of parameters ([`Parameters::default`]) and of inputs ([`start_inputs`]),
//! are read from the variable table, the one place they are written.

use std::path::{Path, PathBuf};

use super::instance::{FmuModel, StepFailure};
use super::logger::{LogCategory, Logger, Status};
use super::state::{ByteReader, ByteWriter};
use super::variables::{
    self, CalculatedField, InputField, ParameterField, Slot, Start, VarType, Variable,
    EXCITATION_ORDERS, FLANK_THESIS_SINGLE_FILM, FLANK_TWO_FLANK, SOLVER_ADAPTIVE,
    SOLVER_THESIS_FIXED_STEP, VARIABLES,
};
use crate::error::Error;
use crate::excitation::{EngineOrder, IdleExcitation};
use crate::metrics::REGIME_FILM_THRESHOLD;
use crate::simulation::{
    Config, FilmOptions, InputCheck, Inputs, Outputs, Simulation, SolverMethod, Variant,
    INPUT_JUMP_WARNING, MAX_INPUT_SPEED, PAIRS,
};
use crate::transmission::TransmissionDef;

/// File name of the shipped reference transaxle (the start value of `transmission_file`).
pub const REFERENCE_FILE_NAME: &str = "reference-transaxle.toml";

/// Number of natural frequencies reported (`eigen.frequency[1..12]`).
pub const EIGEN_COUNT: usize = 12;

/// The FMU's parameters (causality parameter).
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    /// `transmission_file`.
    pub transmission_file: String,
    /// `mesh[i].backlash` \[m\]: 0 (the start value) = the transmission file's value.
    pub backlash: [f64; PAIRS],
    /// `mesh[i].bore_clearance` \[m\]: 0 (the start value) = the transmission file's value.
    pub bore_clearance: [f64; PAIRS],
    /// `model.dof`: 11, 7 or 1.
    pub dof: i32,
    /// `model.single_pair`: 1..7.
    pub single_pair: i32,
    /// `model.flank_model` (enumeration FlankModel).
    pub flank_model: i32,
    /// `solver.method` (enumeration SolverMethod).
    pub solver_method: i32,
    /// `solver.fixed_step` \[s\].
    pub fixed_step: f64,
    /// `solver.tolerance` \[m\].
    pub tolerance: f64,
    /// `initial.steady_film`.
    pub steady_film: bool,
    /// `initial.drive_film_fraction`.
    pub drive_film_fraction: f64,
    /// `solver.jump_correction`.
    pub jump_correction: bool,
    /// `solver.max_step` \[s\].
    pub max_step: f64,
    /// `solver.speed_scaled_max_step`.
    pub speed_scaled_max_step: bool,
    /// `excitation.enabled`: the input shaft follows the built-in idle excitation.
    pub excitation_enabled: bool,
    /// `excitation.mean_speed` \[rad/s\].
    pub excitation_mean_speed: f64,
    /// `excitation.order[k].number`, `.amplitude` \[rad/s²\] and `.phase` \[rad\].
    pub excitation_orders: [EngineOrder; EXCITATION_ORDERS],
}

impl Default for Parameters {
    /// The start values of the variable table (the table is the only place they are written).
    fn default() -> Self {
        let mut p = Parameters {
            transmission_file: String::new(),
            backlash: [0.0; PAIRS],
            bore_clearance: [0.0; PAIRS],
            dof: 0,
            single_pair: 0,
            flank_model: 0,
            solver_method: 0,
            fixed_step: 0.0,
            tolerance: 0.0,
            steady_film: false,
            drive_film_fraction: 0.0,
            jump_correction: false,
            max_step: 0.0,
            speed_scaled_max_step: false,
            excitation_enabled: false,
            excitation_mean_speed: 0.0,
            excitation_orders: [EngineOrder {
                order: 0.0,
                amplitude: 0.0,
                phase: 0.0,
            }; EXCITATION_ORDERS],
        };
        for var in VARIABLES.iter() {
            let Slot::Parameter(field) = var.slot else {
                continue;
            };
            match var.start {
                Start::Real(x) => p.set_real(field, var.element, x),
                Start::Integer(x) => p.set_integer(field, x),
                Start::Boolean(x) => p.set_boolean(field, x),
                Start::String(x) => p.transmission_file = x.to_string(),
                Start::None => {}
            }
        }
        p
    }
}

impl Parameters {
    /// Set the parameter `var` from text (the CLI's `--set NAME=VALUE`): Real and Integer
    /// values as numbers, Booleans as true/false/1/0, Strings verbatim. A Real is checked
    /// against the table's declared rules as fmi2SetReal checks it
    /// ([`check_declared_range`]); the rules that combine values are checked later, by
    /// [`Parameters::config`], [`Parameters::excitation`] and [`Simulation::new`].
    pub fn set_from_text(&mut self, var: &Variable, text: &str) -> Result<(), String> {
        let Slot::Parameter(field) = var.slot else {
            return Err(format!("`{}` is not a parameter", var.name));
        };
        let bad = |what: &str| format!("`{}` = `{text}`: not {what}", var.name);
        match var.var_type {
            VarType::Real => {
                let x: f64 = text.trim().parse().map_err(|_| bad("a number"))?;
                check_declared_range(var, x)?;
                self.set_real(field, var.element, x);
            }
            VarType::Integer | VarType::Enumeration => {
                let x: i32 = text.trim().parse().map_err(|_| bad("an integer"))?;
                self.set_integer(field, x);
            }
            VarType::Boolean => {
                let x = match text.trim() {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    _ => return Err(bad("a Boolean (true/false/1/0)")),
                };
                self.set_boolean(field, x);
            }
            VarType::String => self.transmission_file = text.to_string(),
        }
        Ok(())
    }

    fn set_real(&mut self, field: ParameterField, element: usize, value: f64) {
        match field {
            ParameterField::Backlash => {
                if let Some(slot) = self.backlash.get_mut(element) {
                    *slot = value;
                }
            }
            ParameterField::BoreClearance => {
                if let Some(slot) = self.bore_clearance.get_mut(element) {
                    *slot = value;
                }
            }
            ParameterField::FixedStep => self.fixed_step = value,
            ParameterField::Tolerance => self.tolerance = value,
            ParameterField::MaxStep => self.max_step = value,
            ParameterField::DriveFilmFraction => self.drive_film_fraction = value,
            ParameterField::ExcitationMeanSpeed => self.excitation_mean_speed = value,
            ParameterField::ExcitationOrderNumber
            | ParameterField::ExcitationOrderAmplitude
            | ParameterField::ExcitationOrderPhase => {
                if let Some(o) = self.excitation_orders.get_mut(element) {
                    match field {
                        ParameterField::ExcitationOrderNumber => o.order = value,
                        ParameterField::ExcitationOrderAmplitude => o.amplitude = value,
                        _ => o.phase = value,
                    }
                }
            }
            _ => {}
        }
    }

    /// The Real parameter `field` of element `element` (`None` for a field that is not Real).
    fn real(&self, field: ParameterField, element: usize) -> Option<f64> {
        let order = self.excitation_orders.get(element);
        match field {
            ParameterField::Backlash => self.backlash.get(element).copied(),
            ParameterField::BoreClearance => self.bore_clearance.get(element).copied(),
            ParameterField::FixedStep => Some(self.fixed_step),
            ParameterField::Tolerance => Some(self.tolerance),
            ParameterField::MaxStep => Some(self.max_step),
            ParameterField::DriveFilmFraction => Some(self.drive_film_fraction),
            ParameterField::ExcitationMeanSpeed => Some(self.excitation_mean_speed),
            ParameterField::ExcitationOrderNumber => order.map(|o| o.order),
            ParameterField::ExcitationOrderAmplitude => order.map(|o| o.amplitude),
            ParameterField::ExcitationOrderPhase => order.map(|o| o.phase),
            _ => None,
        }
    }

    /// The Integer (or Enumeration) parameter `field` (`None` for a field that is not one).
    fn integer(&self, field: ParameterField) -> Option<i32> {
        match field {
            ParameterField::ModelDof => Some(self.dof),
            ParameterField::SinglePair => Some(self.single_pair),
            ParameterField::FlankModel => Some(self.flank_model),
            ParameterField::SolverMethod => Some(self.solver_method),
            _ => None,
        }
    }

    fn set_integer(&mut self, field: ParameterField, value: i32) {
        match field {
            ParameterField::ModelDof => self.dof = value,
            ParameterField::SinglePair => self.single_pair = value,
            ParameterField::FlankModel => self.flank_model = value,
            ParameterField::SolverMethod => self.solver_method = value,
            _ => {}
        }
    }

    fn set_boolean(&mut self, field: ParameterField, value: bool) {
        match field {
            ParameterField::SteadyFilm => self.steady_film = value,
            ParameterField::JumpCorrection => self.jump_correction = value,
            ParameterField::SpeedScaledMaxStep => self.speed_scaled_max_step = value,
            ParameterField::ExcitationEnabled => self.excitation_enabled = value,
            _ => {}
        }
    }

    /// The model variant (`model.dof`, `model.single_pair`).
    pub fn variant(&self) -> Result<Variant, Error> {
        match self.dof {
            11 => Ok(Variant::Full),
            7 => Ok(Variant::Torsional),
            1 => self
                .single_pair
                .checked_sub(1)
                .and_then(|p| usize::try_from(p).ok())
                .filter(|&p| p < PAIRS)
                .map(Variant::SinglePair)
                .ok_or_else(|| Error::value("model.single_pair", self.single_pair, "must be 1..7")),
            other => Err(Error::value("model.dof", other, "must be 11, 7 or 1")),
        }
    }

    /// The film options (`model.flank_model`).
    pub fn film(&self) -> Result<FilmOptions, Error> {
        match self.flank_model {
            FLANK_TWO_FLANK => Ok(FilmOptions::default()),
            FLANK_THESIS_SINGLE_FILM => Ok(FilmOptions::thesis()),
            other => Err(Error::value(
                "model.flank_model",
                other,
                "must be 1 (two_flank) or 2 (thesis_single_film)",
            )),
        }
    }

    /// The integrator (`solver.method`).
    pub fn solver_method(&self) -> Result<SolverMethod, Error> {
        match self.solver_method {
            SOLVER_ADAPTIVE => Ok(SolverMethod::Adaptive),
            SOLVER_THESIS_FIXED_STEP => Ok(SolverMethod::ThesisFixed),
            other => Err(Error::value(
                "solver.method",
                other,
                "must be 1 (adaptive) or 2 (thesis_fixed_step)",
            )),
        }
    }

    /// The built-in idle excitation when `excitation.enabled` (the oil temperature stays an
    /// input: the returned excitation's is NaN, and [`drive_inputs`] takes the input's).
    /// Each parameter is within its declared range by the time it is set; together they must
    /// also keep the input shaft within the speeds an input may have: the peak speed
    /// Ω + Σ |A_k| / (n_k Ω) at most [`MAX_INPUT_SPEED`].
    pub fn excitation(&self) -> Result<Option<IdleExcitation>, String> {
        if !self.excitation_enabled {
            return Ok(None);
        }
        let omega = self.excitation_mean_speed;
        let excitation = IdleExcitation {
            mean_speed: omega,
            orders: self.excitation_orders.to_vec(),
            oil_temperature: f64::NAN,
        };
        let peak = excitation.peak_speed();
        if peak.is_nan() || peak > MAX_INPUT_SPEED {
            return Err(format!(
                "`excitation.mean_speed` = {omega} rad/s with the orders of \
                 `excitation.order[k]`: the input shaft would reach {peak} rad/s \
                 (mean speed + sum of A_k / (n_k mean speed)), beyond the {MAX_INPUT_SPEED} rad/s \
                 an input speed may have; lower the mean speed or the amplitudes"
            ));
        }
        Ok(Some(excitation))
    }

    /// The initial drive-film fraction (`initial.steady_film`, `initial.drive_film_fraction`).
    pub fn drive_film_fraction(&self) -> Option<f64> {
        (!self.steady_film).then_some(self.drive_film_fraction)
    }

    /// The simulation configuration for `transmission`.
    pub fn config(&self, transmission: TransmissionDef) -> Result<Config, Error> {
        let mut config = Config::new(transmission);
        config.variant = self.variant()?;
        config.film = self.film()?;
        config.solver.method = self.solver_method()?;
        config.solver.fixed_step = self.fixed_step;
        config.solver.tolerance = self.tolerance;
        config.solver.max_step = self.max_step;
        config.solver.speed_scaled_max_step = self.speed_scaled_max_step;
        config.solver.jump_correction = self.jump_correction;
        config.initial.drive_film_fraction = self.drive_film_fraction();
        config.backlash = self.backlash.map(override_value);
        config.bore_clearance = self.bore_clearance.map(override_value);
        Ok(config)
    }
}

/// A clearance override as the library takes it: 0 = `None` (the definition's value).
fn override_value(value: f64) -> Option<f64> {
    (value != 0.0).then_some(value)
}

/// The inputs at their start values, read from the variable table (the table is the only place
/// they are written, as for [`Parameters::default`]). A field the table lacks would stay NaN,
/// which initialisation refuses; the unit tests check that none does.
pub fn start_inputs() -> Inputs {
    let mut inputs = Inputs {
        angle: f64::NAN,
        speed: f64::NAN,
        acceleration: f64::NAN,
        jerk: f64::NAN,
        oil_temperature: f64::NAN,
    };
    for var in VARIABLES.iter() {
        if let (Slot::Input(field), Start::Real(x)) = (var.slot, var.start) {
            field.set(&mut inputs, x);
        }
    }
    inputs
}

/// The inputs that drive the model at time `t`: the master's `given` inputs, or, with the
/// built-in excitation, its input-shaft kinematics at `t` (angle, speed, acceleration and jerk
/// of [`IdleExcitation::at`]) with the master's oil temperature.
pub fn drive_inputs(excitation: Option<&IdleExcitation>, t: f64, given: &Inputs) -> Inputs {
    match excitation {
        Some(x) => Inputs {
            oil_temperature: given.oil_temperature,
            ..x.at(t)
        },
        None => *given,
    }
}

/// Load the transmission definition named by `transmission_file`: an absolute path is used as
/// is; a relative one (normally a bare file name) is looked up in the FMU's resources
/// directory. Without a resources directory, the reference name gives the compiled-in
/// reference transaxle. Beside the definition, the note to log where the compiled-in copy
/// stands in for a resources directory the master gave (it is not there, or has no
/// `reference-transaxle.toml`): an edited copy in the extracted FMU is then not what runs.
pub fn load_transmission(
    name: &str,
    resources: Option<&Path>,
) -> Result<(TransmissionDef, Option<String>), String> {
    let compiled_in = || TransmissionDef::reference().map_err(|e| e.to_string());
    if name.is_empty() {
        return Err(
            "`transmission_file` = \"\": must name a transmission definition (TOML)".into(),
        );
    }
    let path = Path::new(name);
    if path.is_absolute() {
        return Ok((load_definition_file(name, path)?, None));
    }
    match resources {
        Some(dir) => {
            let candidate = dir.join(path);
            if candidate.is_file() {
                Ok((load_definition_file(name, &candidate)?, None))
            } else if name == REFERENCE_FILE_NAME {
                let why = if dir.is_dir() {
                    "has no such file"
                } else {
                    "does not exist"
                };
                let note = format!(
                    "`transmission_file` = \"{name}\": the resources directory {} {why}, so \
                     the compiled-in copy of the reference transaxle runs (the file this FMU \
                     ships); an edited copy would not be read (check fmuResourceLocation)",
                    dir.display()
                );
                Ok((compiled_in()?, Some(note)))
            } else {
                Err(format!(
                    "`transmission_file` = \"{name}\": no such file in the FMU's resources \
                     directory {} (a relative name is looked up there; give an absolute path \
                     for a file elsewhere)",
                    dir.display()
                ))
            }
        }
        // fmi2Instantiate warned that no resources directory was given.
        None if name == REFERENCE_FILE_NAME => Ok((compiled_in()?, None)),
        None => Err(format!(
            "`transmission_file` = \"{name}\": the master gave no fmuResourceLocation, so a \
             relative name cannot be resolved; give an absolute path"
        )),
    }
}

/// Load the definition file at `path` (named `name` by the master). A rule broken by a value
/// is reported by the library with its field path; this adds the line of that field in the
/// file (parse errors, which the library locates itself, already carry one).
pub fn load_definition_file(name: &str, path: &Path) -> Result<TransmissionDef, String> {
    TransmissionDef::load(path).map_err(|e| {
        let location = if e.field.is_empty() || e.field.starts_with("line ") {
            String::new()
        } else {
            std::fs::read_to_string(path)
                .ok()
                .and_then(|text| field_line(&text, &e.field))
                .map(|line| format!(" (line {line})"))
                .unwrap_or_default()
        };
        if e.field.is_empty() {
            format!("`transmission_file` = \"{name}\": {}: {}", e.origin, e.rule)
        } else {
            format!(
                "`transmission_file` = \"{name}\": {}: field `{}`{location} = {}: {}",
                e.origin, e.field, e.value, e.rule
            )
        }
    })
}

/// The 1-based line of a definition field given as the validator's path — `key`,
/// `table.key`, `array[i].key` or `pairs[i] (name).key` — in TOML `text`: the line that
/// sets the key inside the i-th `[[array]]` (or the `[table]`); the table's header line when
/// the key is not written there (a rule about a missing or a combined value); `None` when
/// the table is not in the text either.
pub fn field_line(text: &str, field: &str) -> Option<usize> {
    // Split "pairs[2] (3rd).backlash_um" into table "pairs", index 2, key "backlash_um".
    let (table_part, key) = match field.rsplit_once('.') {
        Some((t, k)) => (Some(t), k),
        None => (None, field),
    };
    let key = key.split_whitespace().next().unwrap_or(key);
    let (table, index) = match table_part {
        None => (None, None),
        Some(t) => {
            let t = t.split(" (").next().unwrap_or(t);
            match t.split_once('[') {
                Some((name, rest)) => {
                    (Some(name), rest.trim_end_matches(']').parse::<usize>().ok())
                }
                None => (Some(t), None),
            }
        }
    };
    // Walk the lines, tracking which table (and which element of an array of tables) each
    // line belongs to.
    let mut current: Option<(String, usize)> = None;
    let mut counts: Vec<(String, usize)> = Vec::new();
    let mut header_line = None;
    for (number, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if let Some(rest) = line.strip_prefix("[[") {
            let name = rest.split("]]").next().unwrap_or("").trim().to_string();
            let count = match counts.iter_mut().find(|(n, _)| *n == name) {
                Some((_, c)) => {
                    *c += 1;
                    *c - 1
                }
                None => {
                    counts.push((name.clone(), 1));
                    0
                }
            };
            current = Some((name, count));
        } else if let Some(rest) = line.strip_prefix('[') {
            let name = rest.split(']').next().unwrap_or("").trim().to_string();
            current = Some((name, 0));
        } else {
            let in_table = match (&current, table) {
                (None, None) => true,
                (Some((name, i)), Some(t)) => name == t && index.is_none_or(|want| want == *i),
                _ => false,
            };
            let sets_key = line
                .split_once('=')
                .is_some_and(|(k, _)| k.trim().trim_matches('"') == key);
            if in_table && sets_key {
                return Some(number + 1);
            }
            continue;
        }
        if let (Some((name, i)), Some(t)) = (&current, table) {
            if name == t && index.is_none_or(|want| want == *i) && header_line.is_none() {
                header_line = Some(number + 1);
            }
        }
    }
    header_line
}

/// The model once configured and initialised.
#[derive(Debug, Clone)]
struct Built {
    simulation: Simulation,
    /// `eigen.frequency[1..12]`; NaN when the eigen-analysis has no answer at the initial
    /// operating point (see `eigen_warning`).
    eigen_frequencies: [f64; EIGEN_COUNT],
    /// Why the eigen-analysis has no answer at the initial operating point (a shaft at
    /// standstill has no steady film to linearise about), or what to know about its answer (a
    /// complex pair of eigenvalues), said once at `fmi2ExitInitializationMode` as a warning:
    /// the frequencies are a calculated extra, and a run that starts from rest must still
    /// start.
    eigen_warning: Option<String>,
    /// That the reference transaxle came from the compiled-in copy although a resources
    /// directory was given ([`load_transmission`]'s note), said once at
    /// `fmi2ExitInitializationMode` as a warning.
    resource_warning: Option<String>,
    /// Whether the master has been told that `input_shaft.angle` is taken as not driven
    /// (once per run; part of the FMU state, so that a restored run warns as the
    /// uninterrupted one did).
    held_angle_reported: bool,
    /// How many steps in a row, up to the last one, held `input_shaft.angle` (0 after a step
    /// that drove it): a Discard that follows a hold names it, since a smaller step cannot
    /// remove a jump the hold built up (part of the FMU state, as the flag above).
    held_steps: u32,
    /// [`definition_fingerprint`] of the transmission definition the model was built from:
    /// a serialised state restores only onto the same definition.
    definition: u64,
    /// The built-in excitation, when `excitation.enabled` (made once here, so that a step
    /// allocates nothing).
    excitation: Option<IdleExcitation>,
}

/// A fingerprint of a parsed transmission definition (FNV-1a of its `Debug` form, which
/// writes every value, floats to the last bit): the same for the same values, whatever the
/// file's comments or layout. The free-text `description` is left out (it changes no
/// result); every other field counts, the pairs' and bearings' `name`s included (labels, but
/// the error messages of a restored run use them: a conservative choice).
fn definition_fingerprint(def: &TransmissionDef) -> u64 {
    let values = TransmissionDef {
        description: String::new(),
        ..def.clone()
    };
    crate::fmi2::state::fnv1a_64(format!("{values:?}").as_bytes())
}

/// The IdleRattle model behind the generic FMI instance.
#[derive(Debug, Clone)]
pub struct IdleRattle {
    resources: Option<PathBuf>,
    parameters: Parameters,
    inputs: Inputs,
    start_time: f64,
    /// `true` after `fmi2ExitInitializationMode`.
    initialized: bool,
    built: Option<Built>,
}

impl IdleRattle {
    /// [`FmuModel::get_real`] for every variable (its fast path aside).
    #[cold]
    #[inline(never)]
    fn get_real_general(&mut self, var: &Variable, may_initialize: bool) -> Result<f64, String> {
        if var.var_type != VarType::Real {
            return Err(wrong_type(var, VarType::Real));
        }
        let missing = || format!("internal: no Real value for `{}`", var.full_name());
        match var.slot {
            Slot::Input(field) => Ok(field.get(&self.inputs)),
            // Not built (only after a failed initialisation, in the Error state): NaN, a value
            // never computed, not a plausible 0.
            Slot::Output(field) => match self.built(may_initialize)? {
                Some(b) => field
                    .real(b.simulation.outputs(), var.element)
                    .ok_or_else(missing),
                None => Ok(f64::NAN),
            },
            Slot::Calculated(
                what @ (CalculatedField::EffectiveBacklash
                | CalculatedField::EffectiveBoreClearance),
            ) => self.effective_clearance(what, var.element, may_initialize),
            Slot::Calculated(CalculatedField::EigenFrequency) => {
                match self.built(may_initialize)? {
                    Some(b) => b
                        .eigen_frequencies
                        .get(var.element)
                        .copied()
                        .ok_or_else(missing),
                    None => Ok(f64::NAN),
                }
            }
            Slot::Parameter(field) => self.parameters.real(field, var.element).ok_or_else(missing),
        }
    }

    /// The parameters.
    pub fn parameters(&self) -> &Parameters {
        &self.parameters
    }

    /// The current inputs.
    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    /// Build (configure, initialise, eigen-analyse) the simulation if it is not built yet.
    fn ensure_built(&mut self) -> Result<&mut Built, String> {
        if self.built.is_none() {
            let (transmission, resource_warning) = load_transmission(
                &self.parameters.transmission_file,
                self.resources.as_deref(),
            )?;
            let definition = definition_fingerprint(&transmission);
            let config = self
                .parameters
                .config(transmission)
                .map_err(|e| e.to_string())?;
            let mut simulation = Simulation::new(config).map_err(|e| e.to_string())?;
            let excitation = self.parameters.excitation()?;
            let inputs = drive_inputs(excitation.as_ref(), self.start_time, &self.inputs);
            simulation
                .initialize(self.start_time, &inputs)
                .map_err(|e| format!("initialisation: {e}"))?;
            let (eigen_frequencies, eigen_warning) =
                match crate::eigen::analyse(&simulation, &inputs) {
                    // A complex pair of eigenvalues is reported, with a warning.
                    Ok(modes) => (
                        modes.frequencies_hz,
                        (!modes.warnings.is_empty()).then(|| modes.warnings.join("; ")),
                    ),
                    Err(e) => (
                        [f64::NAN; EIGEN_COUNT],
                        Some(format!(
                            "eigen-analysis at the initial operating point: {e}; \
                         eigen.frequency[1..{EIGEN_COUNT}] read NaN (the run itself is not \
                         affected)"
                        )),
                    ),
                };
            self.built = Some(Built {
                simulation,
                eigen_frequencies,
                eigen_warning,
                resource_warning,
                held_angle_reported: false,
                held_steps: 0,
                definition,
                excitation,
            });
        }
        self.built
            .as_mut()
            .ok_or_else(|| "internal: simulation not built".to_string())
    }

    /// The built simulation, building it first when `may_initialize`.
    fn built(&mut self, may_initialize: bool) -> Result<Option<&Built>, String> {
        if may_initialize {
            self.ensure_built()?;
        }
        Ok(self.built.as_ref())
    }

    /// Effective backlash / bore clearance \[m\] of pair `element`, as the built model uses
    /// it: the override when not 0, else the loaded transmission file's value (building the
    /// model first when `may_initialize`; NaN while it is not built, as for the other
    /// calculated values and the outputs).
    fn effective_clearance(
        &mut self,
        what: CalculatedField,
        element: usize,
        may_initialize: bool,
    ) -> Result<f64, String> {
        let Some(built) = self.built(may_initialize)? else {
            return Ok(f64::NAN);
        };
        let sim = &built.simulation;
        let used = match what {
            CalculatedField::EffectiveBacklash => sim.backlash(element),
            _ => sim.bore_clearance(element),
        };
        used.ok_or_else(|| format!("transmission definition has no pair {}", element + 1))
    }

    /// The input or parameter changed: before initialisation is complete the built
    /// simulation no longer matches.
    fn invalidate(&mut self) {
        if !self.initialized {
            self.built = None;
        }
    }
}

/// Pair `.0` (0-based, thesis order) named as the log writes it, as its variables are:
/// `mesh[5] (5th)`, written without allocating (the logEvents messages of every interval use
/// it).
#[derive(Debug, Clone, Copy)]
struct MeshLabel(usize);

impl std::fmt::Display for MeshLabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = crate::transmission::PAIR_NAMES
            .get(self.0)
            .copied()
            .unwrap_or("?");
        write!(f, "mesh[{}] ({name})", self.0 + 1)
    }
}

/// The warning text of an input-angle jump (see [`crate::simulation::InputCheck`]);
/// `excitation`: the built-in excitation drives the shaft (the master sets no input).
/// The warning, once per run, that `input_shaft.angle` is held while the speed turns the
/// shaft (the FMU's and `idle-rattle run`'s).
pub fn held_angle_text(angle: f64, speed: f64) -> String {
    format!(
        "input_shaft.angle = {angle} rad is the value of the previous step although \
         input_shaft.speed = {speed} rad/s turns the shaft: taken as not connected, so the FMU \
         integrates the angle from the speed, acceleration and jerk (said once per run; set \
         input_shaft.angle at every step to drive it: a master that holds every input between \
         slower updates will see the next angle it sends jump against this motion)"
    )
}

/// The warning of an input step whose angle jumps against the motion extrapolated from the
/// previous inputs (the FMU's and `idle-rattle run`'s).
pub fn input_jump_text(check: &InputCheck, angle: f64, excitation: bool) -> String {
    let advice = if excitation {
        "The built-in excitation drives the shaft (excitation.enabled), so no input is at \
         fault: the communication step is too long for its orders; take a shorter one"
    } else {
        "Give mutually consistent angle, speed and acceleration (and jerk) at every step (inputs \
         a master holds over several steps count as inconsistent: the FMU extrapolates the held \
         speed and acceleration), or a smaller communication step"
    };
    format!(
        "input_shaft.angle = {angle} rad jumps by {:+.3e} rad against the angle extrapolated \
         from the previous inputs (angle + speed h + acceleration h^2/2 + jerk h^3/6): \
         {:.3} um at the pitch line of {}, above the {} um threshold; the pinions move by \
         that much at once. {advice}",
        check.angle_jump,
        check.pitch_line_jump * 1e6,
        MeshLabel(check.worst_pair),
        INPUT_JUMP_WARNING * 1e6
    )
}

/// The thinnest film of the last interval over every pair and flank, for a solver failure
/// that no single mesh caused (Newton divergence, error control).
fn thinnest_film_text(outputs: &Outputs) -> String {
    let mut thinnest: Option<(usize, &str, f64)> = None;
    for pair in 0..PAIRS {
        for (flank, film) in [
            ("drive", outputs.min_drive_film.get(pair)),
            ("coast", outputs.min_coast_film.get(pair)),
        ] {
            let Some(&film) = film else { continue };
            if film.is_finite() && thinnest.is_none_or(|(_, _, h)| film < h) {
                thinnest = Some((pair, flank, film));
            }
        }
    }
    match thinnest {
        Some((pair, flank, film)) => format!(
            "thinnest film of the interval: {}, {flank} flank, {:.4} um",
            MeshLabel(pair),
            film * 1e6
        ),
        None => "no finite film in the interval".to_string(),
    }
}

/// The logEvents messages of one interval [t_start, t_end]: new impacts per pair, and a
/// pair's `regime_warning` turning on (naming the minimum film and its flank) or off.
fn log_events(logger: &Logger, before: &Outputs, after: &Outputs, t_start: f64, t_end: f64) {
    for pair in 0..PAIRS {
        let label = MeshLabel(pair);
        let impacts_before = before.impacts.get(pair).copied().unwrap_or(0);
        let impacts_after = after.impacts.get(pair).copied().unwrap_or(0);
        if impacts_after > impacts_before {
            logger.log_args(
                Status::Ok,
                LogCategory::Events,
                format_args!(
                    "t = {t_end:.9} s: {} impact(s) on {label}, {impacts_after} in total",
                    impacts_after - impacts_before,
                ),
            );
        }
        let was = before.regime_warning.get(pair).copied().unwrap_or(false);
        let is = after.regime_warning.get(pair).copied().unwrap_or(false);
        let drive = after.min_drive_film.get(pair).copied().unwrap_or(f64::NAN);
        let coast = after.min_coast_film.get(pair).copied().unwrap_or(f64::NAN);
        let (flank, film) = if coast < drive {
            ("coast", coast)
        } else {
            ("drive", drive)
        };
        let threshold = REGIME_FILM_THRESHOLD * 1e6;
        if is && !was {
            logger.log_args(
                Status::Ok,
                LogCategory::Events,
                format_args!(
                    "t = {t_end:.9} s: regime_warning on for {label}: minimum film {:.4} um \
                     ({flank} flank) in [{t_start:.9}, {t_end:.9}] s, below the {threshold} um \
                     validity threshold of the isoviscous rigid hydrodynamic film (eq. 3.25); \
                     piezoviscous (EHL) or mixed lubrication is likely (thesis section 6.4)",
                    film * 1e6
                ),
            );
        } else if was && !is {
            logger.log_args(
                Status::Ok,
                LogCategory::Events,
                format_args!(
                    "t = {t_end:.9} s: regime_warning off for {label}: minimum film {:.4} um in \
                     [{t_start:.9}, {t_end:.9}] s, back above {threshold} um",
                    film * 1e6
                ),
            );
        }
    }
}

fn value_error(var: &Variable, value: impl std::fmt::Display, rule: impl Into<String>) -> String {
    Error::value(var.full_name(), value, rule).to_string()
}

fn wrong_type(var: &Variable, used: VarType) -> String {
    format!(
        "`{}` is of type {}, not {}",
        var.full_name(),
        var.var_type.xml_name(),
        used.xml_name()
    )
}

/// The rules the variable table declares for a Real value: finite, and within `min`..`max`
/// (overrides: 0, or within `min_nonzero`..`max`). The FMU checks them at fmi2SetReal, the
/// command-line tool at `--set`.
#[inline]
pub fn check_declared_range(var: &Variable, value: f64) -> Result<(), String> {
    let lowest = match var.min_nonzero {
        Some(_) if value == 0.0 => None,
        Some(lo) => Some(lo),
        None => var.min,
    };
    let below = lowest.is_some_and(|lo| value < lo);
    let above = var.max.is_some_and(|hi| value > hi);
    if value.is_finite() && !below && !above {
        return Ok(());
    }
    Err(out_of_declared_range(var, value))
}

/// The error of [`check_declared_range`] (apart, so that the check of every set stays small).
#[cold]
#[inline(never)]
fn out_of_declared_range(var: &Variable, value: f64) -> String {
    if value.is_finite() {
        value_error(var, Number(value), range_text(var))
    } else {
        // NaN or ±inf: say so first (docs/errors.md, "Values"), with the range beside it.
        let range = range_text(var);
        let rule = match range.strip_prefix("must be ") {
            Some(rest) if rest != "finite" => format!("must be finite, and {rest}"),
            _ => "must be finite".to_string(),
        };
        value_error(var, value, rule)
    }
}

/// A number as a user reads it in a message: plainly between 1e-3 and 1e6 (`0.99`, `2000`),
/// else in exponent form (`2e-6`, not `0.000002`; `1e-15`, not fifteen zeros).
#[derive(Debug, Clone, Copy)]
struct Number(f64);

impl std::fmt::Display for Number {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-3..1e6).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

fn range_text(var: &Variable) -> String {
    // The dimensionless unit "1" is no unit to print after a number.
    let unit = var
        .unit
        .filter(|u| *u != "1")
        .map(|u| format!(" {u}"))
        .unwrap_or_default();
    if let (Some(lo), Some(hi)) = (var.min_nonzero.map(Number), var.max.map(Number)) {
        return format!(
            "must be 0 (use the transmission file's value) or within [{lo}, {hi}]{unit}"
        );
    }
    match (var.min.map(Number), var.max.map(Number)) {
        (Some(lo), Some(hi)) => format!("must be within [{lo}, {hi}]{unit}"),
        (Some(lo), None) => format!("must be >= {lo}{unit}"),
        (None, Some(hi)) => format!("must be <= {hi}{unit}"),
        (None, None) => "must be finite".to_string(),
    }
}

impl FmuModel for IdleRattle {
    fn new(resources: Option<PathBuf>) -> Self {
        Self {
            resources,
            parameters: Parameters::default(),
            inputs: start_inputs(),
            start_time: 0.0,
            initialized: false,
            built: None,
        }
    }

    fn set_start_time(&mut self, start_time: f64) {
        self.start_time = start_time;
        self.invalidate();
    }

    #[inline]
    fn check_real(&self, var: &Variable, value: f64) -> Result<(), String> {
        if var.var_type != VarType::Real {
            return Err(wrong_type(var, VarType::Real));
        }
        check_declared_range(var, value)?;
        // Once a transmission is loaded, its viscosity law's validity range applies (before,
        // the range is checked at initialisation).
        if var.slot == Slot::Input(InputField::OilTemperature) {
            if let Some(b) = &self.built {
                b.simulation
                    .check_oil_temperature(value)
                    .map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    }

    fn set_real(&mut self, var: &Variable, value: f64) {
        match var.slot {
            Slot::Input(field) => field.set(&mut self.inputs, value),
            Slot::Parameter(field) => self.parameters.set_real(field, var.element, value),
            Slot::Output(_) | Slot::Calculated(_) => return,
        }
        self.invalidate();
    }

    /// (The inputs and the outputs of a built model, which a master reads at every step,
    /// inline; everything else, and every error, in `IdleRattle::get_real_general`.)
    #[inline]
    fn get_real(&mut self, var: &Variable, may_initialize: bool) -> Result<f64, String> {
        if var.var_type == VarType::Real {
            match var.slot {
                Slot::Input(field) => return Ok(field.get(&self.inputs)),
                Slot::Output(field) if !may_initialize => match &self.built {
                    Some(b) => {
                        if let Some(x) = field.real(b.simulation.outputs(), var.element) {
                            return Ok(x);
                        }
                    }
                    None => return Ok(f64::NAN),
                },
                _ => {}
            }
        }
        self.get_real_general(var, may_initialize)
    }

    fn check_integer(&self, var: &Variable, value: i32) -> Result<(), String> {
        if !matches!(var.var_type, VarType::Integer | VarType::Enumeration) {
            return Err(wrong_type(var, VarType::Integer));
        }
        if let Some(t) = variables::enumeration_type(var) {
            if !t.contains(value) {
                let items: Vec<String> = t
                    .items
                    .iter()
                    .map(|i| format!("{} = {}", i.value, i.name))
                    .collect();
                return Err(value_error(
                    var,
                    value,
                    format!("must be one of {}", items.join(", ")),
                ));
            }
        }
        if var.slot == Slot::Parameter(ParameterField::ModelDof) && ![1, 7, 11].contains(&value) {
            return Err(value_error(var, value, "must be 11, 7 or 1"));
        }
        let below = var.min.is_some_and(|lo| f64::from(value) < lo);
        let above = var.max.is_some_and(|hi| f64::from(value) > hi);
        if below || above {
            return Err(value_error(var, value, range_text(var)));
        }
        Ok(())
    }

    fn set_integer(&mut self, var: &Variable, value: i32) {
        if let Slot::Parameter(field) = var.slot {
            self.parameters.set_integer(field, value);
            self.invalidate();
        }
    }

    fn get_integer(&mut self, var: &Variable, may_initialize: bool) -> Result<i32, String> {
        let missing = || format!("internal: no Integer value for `{}`", var.full_name());
        match var.slot {
            Slot::Output(field) if var.var_type == VarType::Integer => {
                match self.built(may_initialize)? {
                    Some(b) => field
                        .integer(b.simulation.outputs(), var.element)
                        .ok_or_else(missing),
                    None => Ok(0),
                }
            }
            Slot::Parameter(field) => match field {
                ParameterField::ModelDof => Ok(self.parameters.dof),
                ParameterField::SinglePair => Ok(self.parameters.single_pair),
                ParameterField::FlankModel => Ok(self.parameters.flank_model),
                ParameterField::SolverMethod => Ok(self.parameters.solver_method),
                _ => Err(wrong_type(var, VarType::Integer)),
            },
            _ => Err(wrong_type(var, VarType::Integer)),
        }
    }

    fn check_boolean(&self, var: &Variable, _value: bool) -> Result<(), String> {
        if var.var_type != VarType::Boolean {
            return Err(wrong_type(var, VarType::Boolean));
        }
        Ok(())
    }

    fn set_boolean(&mut self, var: &Variable, value: bool) {
        if let Slot::Parameter(field) = var.slot {
            self.parameters.set_boolean(field, value);
            self.invalidate();
        }
    }

    fn get_boolean(&mut self, var: &Variable, may_initialize: bool) -> Result<bool, String> {
        match var.slot {
            Slot::Output(field) if var.var_type == VarType::Boolean => {
                match self.built(may_initialize)? {
                    Some(b) => field
                        .boolean(b.simulation.outputs(), var.element)
                        .ok_or_else(|| format!("internal: no Boolean for `{}`", var.full_name())),
                    None => Ok(false),
                }
            }
            Slot::Parameter(ParameterField::SteadyFilm) => Ok(self.parameters.steady_film),
            Slot::Parameter(ParameterField::JumpCorrection) => Ok(self.parameters.jump_correction),
            Slot::Parameter(ParameterField::SpeedScaledMaxStep) => {
                Ok(self.parameters.speed_scaled_max_step)
            }
            Slot::Parameter(ParameterField::ExcitationEnabled) => {
                Ok(self.parameters.excitation_enabled)
            }
            _ => Err(wrong_type(var, VarType::Boolean)),
        }
    }

    fn check_string(&self, var: &Variable, value: &str) -> Result<(), String> {
        if var.var_type != VarType::String {
            return Err(wrong_type(var, VarType::String));
        }
        if value.is_empty() {
            return Err(value_error(
                var,
                "\"\"",
                "must name a transmission definition (TOML)",
            ));
        }
        Ok(())
    }

    fn set_string(&mut self, var: &Variable, value: &str) {
        if var.slot == Slot::Parameter(ParameterField::TransmissionFile) {
            self.parameters.transmission_file = value.to_string();
            self.invalidate();
        }
    }

    fn get_string(&mut self, var: &Variable) -> Result<String, String> {
        match var.slot {
            Slot::Parameter(ParameterField::TransmissionFile) => {
                Ok(self.parameters.transmission_file.clone())
            }
            _ => Err(wrong_type(var, VarType::String)),
        }
    }

    fn initialize(&mut self, logger: &Logger) -> Result<Status, String> {
        let built = self.ensure_built()?;
        let mut status = Status::Ok;
        for w in built
            .simulation
            .warnings()
            .iter()
            .chain(&built.resource_warning)
            .chain(&built.eigen_warning)
        {
            logger.log(Status::Warning, LogCategory::StatusWarning, w);
            status = Status::Warning;
        }
        if logger.enabled(LogCategory::Events) {
            if let Some(x) = &built.excitation {
                let orders: Vec<String> = x
                    .orders
                    .iter()
                    .map(|o| {
                        format!(
                            "{} x {} rad/s2 (phase {} rad)",
                            o.order, o.amplitude, o.phase
                        )
                    })
                    .collect();
                logger.log(
                    Status::Ok,
                    LogCategory::Events,
                    &format!(
                        "excitation.enabled: the input shaft follows the built-in idle \
                         excitation, mean speed {} rad/s ({:.1} rpm), orders {}; \
                         input_shaft.angle, .speed, .acceleration and .jerk are ignored",
                        x.mean_speed,
                        x.mean_speed * super::variables::RPM_PER_RAD_S,
                        orders.join(", ")
                    ),
                );
            }
            let outputs = built.simulation.outputs();
            let t = built.simulation.time();
            log_events(logger, &Outputs::default(), outputs, t, t);
        }

        self.initialized = true;
        Ok(status)
    }

    fn advance(&mut self, t_end: f64, logger: &Logger) -> Result<Status, StepFailure> {
        let given = self.inputs;
        let built = self
            .built
            .as_mut()
            .filter(|_| self.initialized)
            .ok_or_else(|| StepFailure::Error("internal: doStep before initialisation".into()))?;
        let inputs = drive_inputs(built.excitation.as_ref(), built.simulation.time(), &given);
        let sim = &mut built.simulation;
        let before = *sim.outputs();
        let t_start = sim.time();
        let result = sim.advance(t_end, &inputs);
        let outputs = sim.outputs();
        // The input check belongs to this call only if the simulation got as far as making it
        // (a refused value returns before, leaving the previous call's check in place).
        let check = match &result {
            Ok(()) | Err(Error::Solver(_)) => Some(*sim.input_check()),
            Err(_) => None,
        };
        let mut status = Status::Ok;
        let held_before = built.held_steps;
        if let Some(c) = &check {
            built.held_steps = if c.angle_held {
                built.held_steps.saturating_add(1)
            } else {
                0
            };
        }
        if check.is_some_and(|c| c.angle_held) && !built.held_angle_reported {
            built.held_angle_reported = true;
            logger.log(
                Status::Warning,
                LogCategory::StatusWarning,
                &format!(
                    "fmi2DoStep [{t_start}, {t_end}] s: {}",
                    held_angle_text(inputs.angle, inputs.speed)
                ),
            );
            status = Status::Warning;
        }
        if let Some(check) = check.filter(|c| c.warn) {
            logger.log(
                Status::Warning,
                LogCategory::StatusWarning,
                &format!(
                    "fmi2DoStep [{t_start}, {t_end}] s: {}",
                    input_jump_text(&check, inputs.angle, built.excitation.is_some())
                ),
            );
            status = Status::Warning;
        }
        if logger.enabled(LogCategory::Solver) {
            logger.log_args(
                Status::Ok,
                LogCategory::Solver,
                format_args!(
                    "doStep [{t_start:.9}, {t_end:.9}] s: {} substeps",
                    outputs.substeps
                ),
            );
        }
        if logger.enabled(LogCategory::Events) {
            log_events(logger, &before, outputs, t_start, sim.time());
        }
        match result {
            Ok(()) => Ok(status),
            Err(Error::Solver(e)) => {
                // The mesh named as the variables are (`mesh[5] (5th)`), else the thinnest
                // film of the interval as the likeliest culprit.
                let mut message = match e.mesh {
                    Some(m) => format!(
                        "solver stopped at t = {} s, {}: {}",
                        e.time,
                        MeshLabel(m),
                        e.cause
                    ),
                    None => format!(
                        "solver stopped at t = {} s: {}; {}",
                        e.time,
                        e.cause,
                        thinnest_film_text(outputs)
                    ),
                };
                // The jump is named where it is above the warning threshold, or, below it, at
                // least a tenth of the thinnest film the step began with (a shock into a film
                // already thinner than a micrometre).
                let thinnest_at_start = (0..PAIRS)
                    .filter_map(|i| {
                        let (d, c) = (before.drive_film.get(i)?, before.coast_film.get(i)?);
                        Some(d.min(*c))
                    })
                    .filter(|h| *h > 0.0)
                    .fold(f64::INFINITY, f64::min);
                if let Some(check) = check.filter(|c| {
                    c.warn || (c.pitch_line_jump > 0.1 * thinnest_at_start && c.angle_jump != 0.0)
                }) {
                    message.push_str(&format!(
                        "; at the start of this step the input angle jumped by {:+.3e} rad \
                         ({:.3} um at the pitch line of {}) against the motion extrapolated \
                         over the previous interval: if that interval was too long for the \
                         inputs' variation, roll back to a state before it (or one interval \
                         earlier, if the film was already thin when this step began) and repeat \
                         it with a smaller communication step",
                        check.angle_jump,
                        check.pitch_line_jump * 1e6,
                        MeshLabel(check.worst_pair)
                    ));
                }
                if held_before > 0 {
                    message.push_str(&format!(
                        "; the {held_before} step(s) before this one held input_shaft.angle \
                         (taken as not connected): a held input builds up a jump over the \
                         whole hold that no smaller step removes; send the angle, speed and \
                         acceleration at every step (interpolated between the master's \
                         updates)"
                    ));
                }
                Err(StepFailure::Discard {
                    time: sim.time(),
                    message,
                })
            }
            Err(e) => Err(StepFailure::Error(e.to_string())),
        }
    }

    fn time(&self) -> Option<f64> {
        self.built.as_ref().map(|b| b.simulation.time())
    }

    fn write_state(&self, w: &mut ByteWriter) {
        let p = &self.parameters;
        w.str(&p.transmission_file);
        for v in p.backlash.iter().chain(p.bore_clearance.iter()) {
            w.f64(*v);
        }
        for v in [p.dof, p.single_pair, p.flank_model, p.solver_method] {
            w.i32(v);
        }
        w.f64(p.fixed_step);
        w.f64(p.tolerance);
        w.bool(p.steady_film);
        w.f64(p.drive_film_fraction);
        w.bool(p.jump_correction);
        w.f64(p.max_step);
        w.bool(p.speed_scaled_max_step);
        w.bool(p.excitation_enabled);
        w.f64(p.excitation_mean_speed);
        for o in &p.excitation_orders {
            for v in [o.order, o.amplitude, o.phase] {
                w.f64(v);
            }
        }
        let i = &self.inputs;
        for v in [i.angle, i.speed, i.acceleration, i.jerk, i.oil_temperature] {
            w.f64(v);
        }
        w.f64(self.start_time);
        w.bool(self.initialized);
        match &self.built {
            Some(b) => {
                w.bool(true);
                for f in b.eigen_frequencies {
                    w.f64(f);
                }
                w.bool(b.held_angle_reported);
                w.u32(b.held_steps);
                w.u64(b.definition);
                w.bytes(&b.simulation.serialize_state());
            }
            None => w.bool(false),
        }
    }

    fn read_state(&self, r: &mut ByteReader) -> Result<Self, String> {
        let mut p = Parameters {
            transmission_file: r.str("transmission_file")?,
            ..Parameters::default()
        };
        for k in 0..PAIRS {
            p.backlash[k] = r.f64("mesh.backlash")?;
        }
        for k in 0..PAIRS {
            p.bore_clearance[k] = r.f64("mesh.bore_clearance")?;
        }
        p.dof = r.i32("model.dof")?;
        p.single_pair = r.i32("model.single_pair")?;
        p.flank_model = r.i32("model.flank_model")?;
        p.solver_method = r.i32("solver.method")?;
        p.fixed_step = r.f64("solver.fixed_step")?;
        p.tolerance = r.f64("solver.tolerance")?;
        p.steady_film = r.bool("initial.steady_film")?;
        p.drive_film_fraction = r.f64("initial.drive_film_fraction")?;
        p.jump_correction = r.bool("solver.jump_correction")?;
        p.max_step = r.f64("solver.max_step")?;
        p.speed_scaled_max_step = r.bool("solver.speed_scaled_max_step")?;
        p.excitation_enabled = r.bool("excitation.enabled")?;
        p.excitation_mean_speed = r.f64("excitation.mean_speed")?;
        for o in p.excitation_orders.iter_mut() {
            o.order = r.f64("excitation.order.number")?;
            o.amplitude = r.f64("excitation.order.amplitude")?;
            o.phase = r.f64("excitation.order.phase")?;
        }
        let inputs = Inputs {
            angle: r.f64("input_shaft.angle")?,
            speed: r.f64("input_shaft.speed")?,
            acceleration: r.f64("input_shaft.acceleration")?,
            jerk: r.f64("input_shaft.jerk")?,
            oil_temperature: r.f64("oil_temperature")?,
        };
        let mut model = IdleRattle {
            resources: self.resources.clone(),
            parameters: p,
            inputs,
            start_time: r.f64("start time")?,
            initialized: r.bool("initialized flag")?,
            built: None,
        };
        // The values a setter would have refused are refused here too: a state is bytes a
        // master hands back, and nothing downstream checks them again.
        for var in VARIABLES.iter() {
            let checked = match var.slot {
                Slot::Input(field) => model.check_real(var, field.get(&model.inputs)),
                Slot::Parameter(field) => match (
                    model.parameters.real(field, var.element),
                    model.parameters.integer(field),
                ) {
                    (Some(x), _) => model.check_real(var, x),
                    (None, Some(i)) => model.check_integer(var, i),
                    (None, None) => Ok(()),
                },
                Slot::Output(_) | Slot::Calculated(_) => Ok(()),
            };
            checked.map_err(|e| format!("restored FMU state: {e}"))?;
        }
        if r.bool("built flag")? {
            let mut eigen_frequencies = [0.0; EIGEN_COUNT];
            for f in eigen_frequencies.iter_mut() {
                *f = r.f64("eigen.frequency")?;
            }
            let held_angle_reported = r.bool("held-angle warning flag")?;
            let held_steps = r.u32("held-angle step count")?;
            let saved_definition = r.u64("transmission definition fingerprint")?;
            let sim_bytes = r.bytes("simulation state")?;
            // Rebuild the simulation from the saved parameters (this reloads the transmission
            // file), then overwrite its dynamic state.
            let (transmission, _) = load_transmission(
                &model.parameters.transmission_file,
                model.resources.as_deref(),
            )?;
            let definition = definition_fingerprint(&transmission);
            if definition != saved_definition {
                return Err(format!(
                    "`transmission_file` = \"{}\": the definition it holds now differs from the \
                     one this FMU state was saved with (fingerprint {definition:016x}, saved \
                     {saved_definition:016x}); a state restores only onto the same gearbox",
                    model.parameters.transmission_file
                ));
            }
            let config = model
                .parameters
                .config(transmission)
                .map_err(|e| e.to_string())?;
            let mut simulation = Simulation::new(config).map_err(|e| e.to_string())?;
            let excitation = model.parameters.excitation()?;
            simulation
                .initialize(
                    model.start_time,
                    &drive_inputs(excitation.as_ref(), model.start_time, &model.inputs),
                )
                .map_err(|e| e.to_string())?;
            simulation
                .deserialize_state(sim_bytes)
                .map_err(|e| e.to_string())?;
            model.built = Some(Built {
                simulation,
                eigen_frequencies,
                // Said at the initialisation of the run the state was saved from (and a
                // missing resources directory at fmi2Instantiate).
                eigen_warning: None,
                resource_warning: None,
                held_angle_reported,
                held_steps,
                definition,
                excitation,
            });
        }
        Ok(model)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_defaults_are_the_brief_start_values() {
        let p = Parameters::default();
        assert_eq!(p.transmission_file, "reference-transaxle.toml");
        assert_eq!(p.backlash, [0.0; PAIRS]);
        assert_eq!(p.bore_clearance, [0.0; PAIRS]);
        assert_eq!(
            (p.dof, p.single_pair, p.flank_model, p.solver_method),
            (11, 5, 1, 1)
        );
        assert_eq!((p.fixed_step, p.tolerance), (1e-6, 1e-9));
        assert!(p.steady_film);
        assert_eq!(p.drive_film_fraction, 0.5);
        assert!(p.jump_correction);
        assert!(p.speed_scaled_max_step);
        // The step cap starts at the library's default (the accuracy of README's tables).
        assert_eq!(
            p.max_step,
            crate::simulation::SolverSettings::default().max_step
        );
    }

    #[test]
    fn config_mapping() -> Result<(), Error> {
        let mut p = Parameters::default();
        assert_eq!(p.variant()?, Variant::Full);
        assert_eq!(p.film()?, FilmOptions::default());
        assert_eq!(p.solver_method()?, SolverMethod::Adaptive);
        assert_eq!(p.drive_film_fraction(), None);
        p.dof = 7;
        assert_eq!(p.variant()?, Variant::Torsional);
        p.dof = 1;
        p.single_pair = 7;
        p.flank_model = 2;
        p.solver_method = 2;
        p.steady_film = false;
        p.drive_film_fraction = 0.25;
        assert_eq!(p.variant()?, Variant::SinglePair(6));
        assert_eq!(p.film()?, FilmOptions::thesis());
        assert_eq!(p.solver_method()?, SolverMethod::ThesisFixed);
        assert_eq!(p.drive_film_fraction(), Some(0.25));
        let transmission = crate::transmission::TransmissionDef::reference()?;
        assert!(p.config(transmission.clone())?.solver.jump_correction);
        p.max_step = 1.5e-5;
        assert_eq!(p.config(transmission.clone())?.solver.max_step, 1.5e-5);
        p.jump_correction = false;
        assert!(!p.config(transmission.clone())?.solver.jump_correction);
        assert!(p.config(transmission.clone())?.solver.speed_scaled_max_step);
        p.speed_scaled_max_step = false;
        assert!(!p.config(transmission.clone())?.solver.speed_scaled_max_step);
        // The per-mesh overrides and the solver's step and tolerance reach the configuration
        // unchanged (overrides left at 0 become `None`, so the definition's values apply).
        p.backlash[2] = 97e-6;
        p.bore_clearance[5] = 41e-6;
        p.fixed_step = 2.5e-7;
        p.tolerance = 3e-9;
        let c = p.config(transmission)?;
        assert_eq!(c.backlash[2], Some(97e-6));
        assert_eq!(c.bore_clearance[5], Some(41e-6));
        for i in (0..PAIRS).filter(|&i| i != 2) {
            assert_eq!(c.backlash[i], None, "backlash[{i}]");
        }
        for i in (0..PAIRS).filter(|&i| i != 5) {
            assert_eq!(c.bore_clearance[i], None, "bore_clearance[{i}]");
        }
        assert_eq!(c.solver.fixed_step, 2.5e-7);
        assert_eq!(c.solver.tolerance, 3e-9);
        p.single_pair = 8;
        let e = p.variant().err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("model.single_pair") && e.contains('8'), "{e}");
        p.dof = 5;
        let e = p.variant().err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("model.dof") && e.contains('5'), "{e}");
        Ok(())
    }

    /// The model's initial inputs are the table's start values, field by field (the table
    /// has exactly one input per field, so none is left at the NaN placeholder).
    #[test]
    fn start_inputs_are_the_tables_start_values() {
        let inputs = start_inputs();
        let fields = [
            InputField::Angle,
            InputField::Speed,
            InputField::Acceleration,
            InputField::Jerk,
            InputField::OilTemperature,
        ];
        for field in fields {
            let vars: Vec<&Variable> = VARIABLES
                .iter()
                .filter(|v| v.slot == Slot::Input(field))
                .collect();
            assert_eq!(vars.len(), 1, "{field:?}: one input variable");
            assert_eq!(vars[0].start, Start::Real(field.get(&inputs)), "{field:?}");
        }
        assert_eq!(IdleRattle::new(None).inputs(), &inputs);
    }

    /// A restored FMU state is checked as the setters check: a `model.single_pair` no
    /// setter would take (here i32::MIN, whose `- 1` used to overflow in `variant`) or an
    /// input out of its range is refused with the variable's name; the state as written
    /// restores.
    #[test]
    fn a_restored_state_holds_only_values_a_setter_would_take() {
        let model = IdleRattle::new(None);
        let restore = |m: &IdleRattle| {
            let mut w = ByteWriter::new();
            m.write_state(&mut w);
            let bytes = w.into_bytes();
            model.read_state(&mut ByteReader::new(&bytes)).map(|_| ())
        };
        assert_eq!(restore(&model), Ok(()));
        let mut bad_pair = IdleRattle::new(None);
        bad_pair.parameters.dof = 1;
        bad_pair.parameters.single_pair = i32::MIN;
        assert!(bad_pair.parameters.variant().is_err());
        let error = restore(&bad_pair).expect_err("single_pair i32::MIN must be refused");
        assert!(
            error.contains("restored FMU state") && error.contains("model.single_pair"),
            "{error}"
        );
        let mut bad_speed = IdleRattle::new(None);
        bad_speed.inputs.speed = f64::NAN;
        let error = restore(&bad_speed).expect_err("a NaN input speed must be refused");
        assert!(error.contains("input_shaft.speed"), "{error}");
    }

    /// A transmission file that is not a regular file (here /dev/zero, which would be read
    /// forever) or larger than the limit is refused before it is read, naming the rule.
    #[test]
    fn a_transmission_path_to_a_device_or_a_huge_file_is_refused() {
        #[cfg(unix)]
        {
            let error = load_transmission("/dev/zero", None).expect_err("/dev/zero");
            assert!(error.contains("not a regular file"), "{error}");
        }
        let dir = std::env::temp_dir().join(format!("idle-rattle-huge-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temporary directory");
        let huge = dir.join("huge.toml");
        let file = std::fs::File::create(&huge).expect("create");
        file.set_len(crate::transmission::MAX_DEFINITION_BYTES + 1)
            .expect("a sparse file");
        let error = load_transmission(huge.to_str().expect("UTF-8 path"), None);
        let _ = std::fs::remove_dir_all(&dir);
        let error = error.expect_err("a file above the limit");
        assert!(error.contains("larger than 16777216 bytes"), "{error}");
    }

    /// The overrides accept 0 (the file's value) and [min_nonzero, max]; the refusal names
    /// the variable, the value and both rules.
    #[test]
    fn clearance_overrides_accept_zero_or_their_range() {
        let model = IdleRattle::new(None);
        let backlash = variables::by_name("mesh[3].backlash").expect("mesh[3].backlash");
        let bore = variables::by_name("mesh[3].bore_clearance").expect("mesh[3].bore_clearance");
        for (var, lo) in [(backlash, 1e-6), (bore, 1e-7)] {
            assert_eq!(var.start, Start::Real(0.0));
            assert_eq!(
                (var.min, var.max, var.min_nonzero),
                (Some(0.0), Some(1e-3), Some(lo))
            );
            for ok in [0.0, lo, 1e-4, 1e-3] {
                assert_eq!(model.check_real(var, ok), Ok(()), "{} = {ok}", var.name);
            }
            for bad in [0.5 * lo, -lo, 1.1e-3, f64::NAN, f64::INFINITY] {
                let e = model.check_real(var, bad).err().unwrap_or_default();
                // Numbers below 1e-3 in exponent form (`5e-7`, `[1e-6, 0.001]`).
                assert!(
                    e.contains(&format!("`{}` = {}", var.name, Number(bad)))
                        && e.contains("0 (use the transmission file's value) or within")
                        && e.contains("must be finite") != bad.is_finite()
                        && e.contains(&format!("[{lo:e}, 0.001] m")),
                    "{e}"
                );
            }
        }
    }

    /// The message form of numbers: plain from 1e-3 up to 1e6, exponent form outside.
    #[test]
    fn numbers_in_messages() {
        let text = |x: f64| Number(x).to_string();
        assert_eq!(text(0.001), "0.001");
        assert_eq!(text(0.99), "0.99");
        assert_eq!(text(2000.0), "2000");
        assert_eq!(text(-0.5), "-0.5");
        assert_eq!(text(0.0), "0");
        assert_eq!(text(2e-6), "2e-6");
        assert_eq!(text(-1e-5), "-1e-5");
        assert_eq!(text(1e-15), "1e-15");
        assert_eq!(text(1e6), "1e6");
        assert_eq!(text(f64::NAN), "NaN");
    }

    /// A solver failure no single mesh caused is attributed to the thinnest film.
    #[test]
    fn thinnest_film_names_pair_flank_and_film() {
        let mut o = Outputs {
            min_drive_film: [5e-6; PAIRS],
            min_coast_film: [7e-6; PAIRS],
            ..Outputs::default()
        };
        o.min_coast_film[2] = 0.25e-6;
        o.min_drive_film[4] = f64::NAN;
        assert_eq!(
            thinnest_film_text(&o),
            "thinnest film of the interval: mesh[3] (3rd), coast flank, 0.2500 um"
        );
        let none = Outputs {
            min_drive_film: [f64::NAN; PAIRS],
            min_coast_film: [f64::NAN; PAIRS],
            ..Outputs::default()
        };
        assert_eq!(thinnest_film_text(&none), "no finite film in the interval");
    }

    #[test]
    fn field_lines_of_validator_paths() {
        let text = "description = \"x\"\n\
                    input_shaft_inertia = 2e-3\n\
                    [lubricant]\n\
                    law = \"vogel\"\n\
                    t_min_c = -20.0 # comment\n\
                    [[pairs]]\n\
                    name = \"1st\"\n\
                    backlash_um = 150.0\n\
                    [[pairs]]\n\
                    name = \"2nd\"\n\
                    backlash_um = 130.0\n\
                    [[shafts]]\n\
                    mass = 5.0\n";
        assert_eq!(field_line(text, "input_shaft_inertia"), Some(2));
        assert_eq!(field_line(text, "lubricant.t_min_c"), Some(5));
        assert_eq!(field_line(text, "pairs[0] (1st).backlash_um"), Some(8));
        assert_eq!(field_line(text, "pairs[1] (2nd).backlash_um"), Some(11));
        // Not written in the pair: its header.
        assert_eq!(field_line(text, "pairs[1] (2nd).wheel_inertia"), Some(9));
        assert_eq!(field_line(text, "shafts[0].mass"), Some(13));
        assert_eq!(field_line(text, "shafts[1].mass"), None);
        assert_eq!(field_line(text, "bearings[0].stiffness"), None);
        assert_eq!(field_line("", "pairs"), None);
    }

    #[test]
    fn transmission_file_resolution() {
        let e = load_transmission("nope.toml", Some(Path::new("/nonexistent dir"))).err();
        let e = e.unwrap_or_default();
        assert!(
            e.contains("nope.toml") && e.contains("/nonexistent dir"),
            "{e}"
        );
        let e = load_transmission("nope.toml", None)
            .err()
            .unwrap_or_default();
        assert!(e.contains("nope.toml") && e.contains("absolute"), "{e}");
        let e = load_transmission("/abs/x%y.toml", None)
            .err()
            .unwrap_or_default();
        assert!(e.contains("/abs/x%y.toml"), "{e}");
        let e = load_transmission("", None).err().unwrap_or_default();
        assert!(e.contains("transmission_file"), "{e}");
    }
}
