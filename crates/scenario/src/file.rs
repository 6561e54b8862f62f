//! Scenario files (`scenarios/*.toml`): what to plan, on which ground, with which contact,
//! servo and simulation settings.
//!
//! Every key is optional: a missing key takes the built-in default (the paper's Fig. 5 walk),
//! so `gaitlab scenario --print-default` prints a complete, valid file. Unknown keys and wrong
//! types are errors with the file, line and key (`deny_unknown_fields`); values outside their
//! allowed range are errors naming the file, line, key and the range.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::error::ScenarioError;

/// A number with its place in the file.
pub(crate) type Num = Option<Spanned<f64>>;

/// A parsed scenario file, before defaults are applied.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name (default: the file stem, or `default`).
    pub name: Option<String>,
    /// One line saying what the scenario shows.
    pub description: Option<String>,
    /// `[robot]`.
    #[serde(default)]
    pub robot: RobotSection,
    /// `[gait]`: the paper's walking parameters.
    #[serde(default)]
    pub gait: GaitSection,
    /// `[search]`: how (x_sd, x_ed, y_sd, y_ed) are chosen (eqs. 11–12).
    #[serde(default)]
    pub search: SearchSection,
    /// `[terrain]`.
    #[serde(default)]
    pub terrain: TerrainSection,
    /// `[contact]`: the ground contact law (App. C).
    #[serde(default)]
    pub contact: ContactSection,
    /// `[servo]`: joint PD gains.
    #[serde(default)]
    pub servo: ServoSection,
    /// `[sim]`.
    #[serde(default)]
    pub sim: SimSection,
    /// `[control]`: the walking controller's stabiliser.
    #[serde(default)]
    pub control: ControlSection,
    /// `[output]`.
    #[serde(default)]
    pub output: OutputSection,
    /// `[limits]`: how much work a run may ask for before it is refused.
    #[serde(default)]
    pub limits: LimitsSection,
    /// `[actuators]`: the actuator of each joint kind, by catalog name (`docs/actuators.md`).
    #[serde(default)]
    pub actuators: ActuatorsSection,
}

/// `[robot]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// URDF path, relative to the scenario file's folder (default: the shipped biped).
    pub urdf: Option<PathBuf>,
}

/// `[gait]`: the paper's parameters (Section III–IV). Lengths m, times s, angles rad.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSection {
    /// K: number of steps.
    pub steps: Option<Spanned<i64>>,
    /// D_s: step length, m.
    pub ds: Num,
    /// T_c: step period, s.
    pub tc: Num,
    /// T_d: double-support interval, s.
    pub td: Num,
    /// T_m: time of the swing apex after kT_c, s.
    pub tm: Num,
    /// q_b: foot angle at toe-off, rad (positive toe up; −0.2 lifts the heel).
    pub q_b: Num,
    /// q_f: foot angle at heel strike, rad (positive toe up).
    pub q_f: Num,
    /// L_ao: x of the swing apex from the start foothold, m.
    pub l_ao: Num,
    /// H_ao: height of the swing apex (ankle), m.
    pub h_ao: Num,
    /// H_hmax: hip (trunk mass centre) height at mid single support, m (eq. 7).
    pub h_hmax: Num,
    /// H_hmin: hip height at mid double support, m (eq. 7).
    pub h_hmin: Num,
    /// `"fixed"` (use h_hmax / h_hmin) or `"auto"` (highest feasible).
    pub hip_height: Option<Spanned<String>>,
    /// Lateral distance between the two ankles, m.
    pub step_width: Num,
    /// `"apart"` (feet at step width) or `"together"` to start from.
    pub start_stance: Option<Spanned<String>>,
    /// What H_ao measures: `"ankle"` (eq. 3: the ankle's apex height) or `"sole_clearance"`
    /// (the sole's height above the ground at the apex).
    pub apex: Option<Spanned<String>>,
    /// Foot motion while it pivots on toe or heel: `"splined"` (the paper's independent
    /// splines) or `"fixed"` (the ankle rotates rigidly about the fixed edge).
    pub pivot: Option<Spanned<String>>,
    /// Knots of the foot angle θ_a: `"paper"` (eq. 1's four) or `"apex_knot"` (a fifth at
    /// T_m, between the toe-off and heel-strike angles).
    pub foot_angle: Option<Spanned<String>>,
}

/// `[search]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchSection {
    /// `"refined"` (coarse to fine) or `"exhaustive"` (the paper's grid).
    pub method: Option<Spanned<String>>,
    /// Grid resolution of the exhaustive search, m.
    pub resolution: Num,
    /// `"paper"` (x_sd, x_ed, y_sd, y_ed) or `"lateral_mid_knot"` (plus y_ms).
    pub family: Option<Spanned<String>>,
    /// Fixed hip parameters (all four, and y_ms with the mid-knot family): no search, m.
    pub x_sd: Num,
    /// See `x_sd`.
    pub x_ed: Num,
    /// See `x_sd`.
    pub y_sd: Num,
    /// See `x_sd`.
    pub y_ed: Num,
    /// See `x_sd`.
    pub y_ms: Num,
    /// Run a plan whose planned minimum margin is negative (default `false`: refused, as the
    /// walk cannot balance by itself); recorded in `summary.json`.
    pub allow_negative_margin: Option<bool>,
}

/// `[terrain]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainSection {
    /// `"flat"`, `"slopes"` (Fig. 6), `"stairs"` or `"patches"` (only the listed patches).
    pub kind: Option<Spanned<String>>,
    /// slopes: ground angle under the left foot's footholds, rad (positive rises forward).
    pub left_slope: Num,
    /// slopes: ground angle under the right foot's footholds, rad.
    pub right_slope: Num,
    /// slopes: length of each sloped foothold patch along x, m.
    pub patch_length: Num,
    /// stairs: x where the first tread starts, m.
    pub x_start: Num,
    /// stairs: tread depth, m.
    pub tread: Num,
    /// stairs: rise per step, m.
    pub rise: Num,
    /// stairs: number of treads.
    pub count: Option<Spanned<i64>>,
    /// Extra patches (obstacles, platforms), on top of the kind's own.
    #[serde(default)]
    pub patch: Vec<PatchSection>,
}

/// `[[terrain.patch]]`: a planar rectangle, `z = z0 + tan(slope) (x − x_ref)`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatchSection {
    /// Lower x bound, m.
    pub x_min: Spanned<f64>,
    /// Upper x bound, m.
    pub x_max: Spanned<f64>,
    /// Lower y bound, m (default −1).
    pub y_min: Num,
    /// Upper y bound, m (default 1).
    pub y_max: Num,
    /// Height at x_ref, m.
    pub z0: Spanned<f64>,
    /// Reference x of z0, m (default x_min).
    pub x_ref: Num,
    /// Ground angle, rad (default 0).
    pub slope: Num,
}

/// `[contact]`: App. C.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    /// `"hertz"` (eq. 20) or `"spring_damper"` (eq. 19).
    pub law: Option<Spanned<String>>,
    /// E_m: Young's modulus of the contact, Pa.
    pub e_m: Num,
    /// C_r: coefficient of restitution, in [0, 1].
    pub cr: Num,
    /// v_t: transition velocity of eq. (20), m/s.
    pub v_t: Num,
    /// μ: friction coefficient (eq. 21).
    pub mu: Num,
    /// K_f: stiffness of eq. (19), N/m.
    pub k_f: Num,
    /// D_f: damping of eq. (19), N s/m.
    pub d_f: Num,
    /// `"layer"` (a rubber layer over the sole on a grid) or `"spheres"` (the URDF's sole
    /// spheres with `law`).
    pub sole: Option<Spanned<String>>,
    /// E_c: compression modulus of the sole's rubber layer, Pa.
    pub layer_modulus: Num,
    /// h: thickness of the layer, m.
    pub layer_thickness: Num,
    /// τ: retardation time of the layer (Kelvin–Voigt damping τ·E_c/h per unit area), s.
    pub layer_retardation: Num,
    /// Grid points of the layer along the sole (odd).
    pub layer_nx: Option<Spanned<i64>>,
    /// Grid points of the layer across the sole (odd).
    pub layer_ny: Option<Spanned<i64>>,
}

/// `[servo]`: PD gains per joint kind (both legs alike), N m/rad and N m s/rad.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoSection {
    /// Proportional gains.
    #[serde(default)]
    pub kp: GainTable,
    /// Derivative gains.
    #[serde(default)]
    pub kd: GainTable,
}

/// A gain per joint kind.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainTable {
    /// Hip yaw.
    pub hip_yaw: Num,
    /// Hip roll.
    pub hip_roll: Num,
    /// Hip pitch.
    pub hip_pitch: Num,
    /// Knee.
    pub knee: Num,
    /// Ankle pitch.
    pub ankle_pitch: Num,
    /// Ankle roll.
    pub ankle_roll: Num,
}

impl GainTable {
    /// The six entries in leg-joint order.
    pub fn entries(&self) -> [(&'static str, &Num); 6] {
        [
            ("hip_yaw", &self.hip_yaw),
            ("hip_roll", &self.hip_roll),
            ("hip_pitch", &self.hip_pitch),
            ("knee", &self.knee),
            ("ankle_pitch", &self.ankle_pitch),
            ("ankle_roll", &self.ankle_roll),
        ]
    }
}

/// `[sim]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// Time step, s.
    pub dt: Num,
    /// Time simulated after the plan ends (standing still), s.
    pub settle: Num,
    /// Total simulated time, s (default: plan duration + settle).
    pub duration: Num,
    /// Servo integration: `"explicit"` (default) or `"implicit"` (rapier integrates Kp and Kd
    /// backward-Euler; stiff gains stay stable at larger steps).
    pub servo: Option<Spanned<String>>,
    /// What the URDF effort limit does: `"clip"` (default: the torque is clipped, an actuator
    /// of exactly that size) or `"report"` (the demanded torque is applied and the limit only
    /// counted: actuator sizing).
    pub effort_limit: Option<Spanned<String>>,
    /// The servo's position target between control ticks: `"ramp"` (default: moved with the
    /// commanded speed, reaching the tick's target at its end) or `"hold"` (the tick's target
    /// held over its simulator steps).
    pub servo_target: Option<Spanned<String>>,
    /// The dynamics engine: `"tree"` (default: gaitlab's own tree dynamics,
    /// `crates/sim/src/tree.rs`) or `"rapier"` (rapier3d-f64's multibody).
    pub engine: Option<Spanned<String>>,
    /// Check `dt` against the ground contact's natural period (default `true`;
    /// `sim::contact_step_limit`): `false` runs a step the contact cannot resolve, for a study
    /// of exactly that (the divergence watch still ends a non-physical run).
    pub check_contact_step: Option<bool>,
}

/// `[control]`: the walking controller (see `docs/control.md`).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSection {
    /// Whether the stabiliser runs (`false`: open-loop tracking of the planned angles).
    pub stabilizer: Option<bool>,
    /// Control (and log) rate, Hz.
    pub rate_hz: Num,
    /// k_dcm: DCM error to desired-ZMP gain, dimensionless.
    pub k_dcm: Num,
    /// k_zmp: ZMP-tracking gain, 1/s.
    pub k_zmp: Num,
    /// k_com: direct DCM feedback on the trunk offset, 1/s.
    pub k_com: Num,
    /// T_leak: time constant pulling the trunk offset back to the plan, s.
    pub leak_time: Num,
    /// Largest horizontal trunk offset, m.
    pub max_offset: Num,
    /// Trunk attitude gain, rad/rad.
    pub k_att: Num,
    /// Inset of the desired ZMP from the planned support-polygon edge, m.
    pub zmp_inset: Num,
    /// Fraction of the correction's joint rate fed to the servo's velocity target.
    pub rate_feed: Num,
    /// Place the swing foot relative to the measured stance foot.
    pub foot_placement: Option<bool>,
    /// `control.landing_height`.
    pub landing_height: Option<bool>,
    /// `control.pivot_guard`.
    pub pivot_guard: Option<bool>,
    /// Add quasi-static feed-forward torques to the servo.
    pub feedforward: Option<bool>,
    /// Swing-foot clearance guard, m (0: off).
    pub clearance: Num,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Rate of `/tf` in the log, Hz (default: every control tick).
    pub log_rate_hz: Num,
    /// Moving window of the summary's windowed torque and speed peaks, s (default 0.01).
    pub peak_window_s: Num,
}

/// A text value with its place in the file.
pub(crate) type Text = Option<Spanned<String>>;

/// `[actuators]`: the actuator assigned to each joint kind (both legs alike), by the name of a
/// catalog entry: the shipped catalog (`assets/actuators.toml`) or `catalog`'s file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorsSection {
    /// A catalog file of `[[actuator]]` tables, relative to this file; its entries add to the
    /// shipped ones (a name may not be defined twice).
    pub catalog: Text,
    /// Hip yaw.
    pub hip_yaw: Text,
    /// Hip roll.
    pub hip_roll: Text,
    /// Hip pitch.
    pub hip_pitch: Text,
    /// Knee.
    pub knee: Text,
    /// Ankle pitch.
    pub ankle_pitch: Text,
    /// Ankle roll.
    pub ankle_roll: Text,
    /// Width of the torque–speed envelope's speed bands, rad/s (default 0.5).
    pub band_width: Num,
    /// Whether the assigned actuators' reflected inertia J_r N² enters the simulated joints
    /// (default true).
    pub in_dynamics: Option<bool>,
}

impl ActuatorsSection {
    /// The six assignments in leg-joint order.
    pub fn entries(&self) -> [(&'static str, &Text); 6] {
        [
            ("hip_yaw", &self.hip_yaw),
            ("hip_roll", &self.hip_roll),
            ("hip_pitch", &self.hip_pitch),
            ("knee", &self.knee),
            ("ankle_pitch", &self.ankle_pitch),
            ("ankle_roll", &self.ankle_roll),
        ]
    }
}

/// `[limits]`: bounds on the work a run asks for, checked against an estimate before it
/// starts (a run beyond one is refused with the estimate and the key to raise).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    /// Simulator steps of one run, and rows of one `gaitlab plan` CSV (default 2e6).
    pub max_steps: Num,
    /// Size of one MCAP log, bytes (default 2e9).
    pub max_log_bytes: Num,
    /// Memory one run keeps for its statistics, bytes (default 4e9).
    pub max_memory_bytes: Num,
}

/// A scenario file read from disk or the built-in default, with its text and origin.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// Name used in messages (`path` or `<built-in default>`).
    pub source_name: String,
    /// Folder that relative paths in the file are resolved against.
    pub base_dir: PathBuf,
    /// The file's text.
    pub text: String,
    /// Parsed content.
    pub file: ScenarioFile,
    /// The `--set KEY=VALUE` overrides applied to the file's text (already in `text`).
    pub overrides: Vec<String>,
    /// Where each line of `text` came from: `None` for the file's own line (its number is
    /// kept in `file_lines`), `Some(i)` for the line `overrides[i]` wrote.
    origins: Vec<Option<usize>>,
    /// The file's own line number of each line of `text` (0 for an override's line).
    file_lines: Vec<usize>,
    /// The file's name alone (`source_name` adds the overrides), for line messages.
    file_name: String,
}

impl LoadedScenario {
    /// The built-in default scenario (Fig. 5, level ground, 10 steps): the embedded text of
    /// `scenarios/level_ground.toml`.
    pub fn builtin_default() -> LoadedScenario {
        match Self::from_str(
            crate::DEFAULT_SCENARIO_TOML,
            "<built-in default: scenarios/level_ground.toml>",
        ) {
            Ok(s) => s,
            // The embedded file is parsed by the test suite; failing here is a build bug.
            Err(e) => panic!("the embedded default scenario is invalid: {e}"),
        }
    }

    /// Reads and parses a scenario file.
    pub fn from_file(path: &Path) -> Result<LoadedScenario, ScenarioError> {
        let text = read_text(path, "scenario")?;
        let mut s = Self::from_str(&text, &path.display().to_string())?;
        s.base_dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        if s.file.name.is_none() {
            s.file.name = path.file_stem().map(|n| n.to_string_lossy().into_owned());
        }
        Ok(s)
    }

    /// Parses scenario text; `source_name` appears in messages.
    pub fn from_str(text: &str, source_name: &str) -> Result<LoadedScenario, ScenarioError> {
        let n = text.lines().count().max(1);
        Self::parse_with(
            text.to_string(),
            source_name.into(),
            Vec::new(),
            vec![None; n],
            (1..=n).collect(),
        )
    }

    fn parse_with(
        text: String,
        source_name: String,
        overrides: Vec<String>,
        origins: Vec<Option<usize>>,
        file_lines: Vec<usize>,
    ) -> Result<LoadedScenario, ScenarioError> {
        let file_name = source_name.clone();
        let mut sc = LoadedScenario {
            source_name,
            file_name,
            base_dir: PathBuf::from("."),
            text,
            file: ScenarioFile::default(),
            overrides,
            origins,
            file_lines,
        };
        sc.file = toml::from_str(&sc.text).map_err(|e| ScenarioError::Input {
            message: sc.toml_message(&e),
        })?;
        Ok(sc)
    }

    /// A TOML parse or type error as `file: line N: key: message`, or `file: --set K=V: …`
    /// where an override wrote the line.
    fn toml_message(&self, e: &toml::de::Error) -> String {
        let msg = toml_error(&self.text, e);
        match e.span() {
            Some(span) => {
                let line = line_of(&self.text, span.start);
                let rest = msg
                    .strip_prefix(&format!("line {line}"))
                    .unwrap_or(&msg)
                    .to_string();
                format!("{}{rest}", self.place_of_line(line))
            }
            None => format!("{}: {msg}", self.file_name),
        }
    }

    /// `file: line N` for a line of `text` that is the file's own line N, or
    /// `file: --set K=V` for a line an override wrote.
    fn place_of_line(&self, line: usize) -> String {
        match self.origins.get(line - 1) {
            Some(Some(i)) => format!("{}: --set {}", self.file_name, self.overrides[*i]),
            _ => match self.file_lines.get(line - 1) {
                Some(&n) => format!("{}: line {n}", self.file_name),
                None => format!("{}: line {line}", self.file_name),
            },
        }
    }

    /// Where the byte at `offset` of `text` came from: `file: line N` (the user's own line
    /// number) or `file: --set K=V`.
    pub fn place(&self, offset: usize) -> String {
        if self.text.is_empty() {
            return self.file_name.clone();
        }
        self.place_of_line(line_of(&self.text, offset))
    }

    /// The scenario with `key=value` overrides (`gaitlab run --set gait.h_ao=0.2`): each value
    /// is one TOML value (a bare word that is not TOML is taken as a string:
    /// `sim.servo=implicit`; a value with a line break is refused, so an override sets exactly
    /// one key) and replaces the key's line (`key = …` in its `[section]`, or a dotted
    /// `section.key = …` at the top), or is added to the section (which is added to the file
    /// if missing). The result is parsed and, by [`crate::resolve`], range-checked exactly like
    /// a file; every message names the user's file and line, or the override that wrote the
    /// line. Keys nested in an inline table (`servo.kp.knee`) are refused: set the whole table
    /// (`servo.kp={ knee = 9000.0 }`).
    pub fn with_overrides(&self, sets: &[String]) -> Result<LoadedScenario, ScenarioError> {
        if sets.is_empty() {
            return Ok(self.clone());
        }
        let mut lines: Vec<String> = self.text.lines().map(str::to_string).collect();
        let mut origins = self.origins.clone();
        let mut file_lines = self.file_lines.clone();
        origins.resize(lines.len(), None);
        file_lines.resize(lines.len(), 0);
        let first = self.overrides.len();
        for (k, set) in sets.iter().enumerate() {
            let bad =
                |why: &str| ScenarioError::input(format!("--set {}: {why}", set.escape_debug()));
            if set.contains(['\n', '\r']) {
                return Err(bad(
                    "the value has a line break: an override sets one key to one value (give each key its own --set)",
                ));
            }
            let (key, value) = set
                .split_once('=')
                .ok_or_else(|| bad("expected KEY=VALUE, e.g. --set gait.h_ao=0.2"))?;
            let (key, value) = (key.trim(), value.trim());
            let parts: Vec<&str> = key.split('.').map(str::trim).collect();
            let word = |p: &&str| {
                !p.is_empty()
                    && p.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            };
            if !parts.iter().all(word) || parts.len() > 2 {
                return Err(bad(
                    "the key must be a scenario key such as gait.h_ao or name (a key inside an inline table: set the whole table)",
                ));
            }
            let one_value = toml::from_str::<toml::Table>(&format!("v = {value}"))
                .is_ok_and(|t| t.len() == 1 && t.contains_key("v"));
            let value = if one_value {
                value.to_string()
            } else {
                toml::Value::String(value.to_string()).to_string()
            };
            let (at, replaced) = set_key(&mut lines, &parts, &value);
            if replaced {
                origins[at] = Some(first + k);
                file_lines[at] = 0;
            } else {
                let added = lines.len() - origins.len();
                for _ in 0..added {
                    origins.insert(at, Some(first + k));
                    file_lines.insert(at, 0);
                }
            }
        }
        let text = lines.join("\n") + "\n";
        let overrides: Vec<String> = self.overrides.iter().chain(sets).cloned().collect();
        let mut out =
            Self::parse_with(text, self.file_name.clone(), overrides, origins, file_lines)?;
        out.base_dir = self.base_dir.clone();
        if out.file.name.is_none() {
            out.file.name = self.file.name.clone();
        }
        out.source_name = format!(
            "{} (with --set {})",
            self.file_name,
            out.overrides.join(" --set ")
        );
        Ok(out)
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        self.file.name.as_deref().unwrap_or("default")
    }

    /// 1-based line of a byte offset in the file's text (with the overrides applied; see
    /// [`LoadedScenario::place`] for the user's own line).
    pub fn line_of(&self, offset: usize) -> usize {
        line_of(&self.text, offset)
    }
}

/// Sets `parts` (`[key]` at the top or `[section, key]`) to the TOML `value` in `lines`:
/// replaces the key's line (`key = …` under `[section]`, or `section.key = …` at the top) or
/// adds one — after the top's dotted `section.` keys if the file writes the section that way,
/// at the end of `[section]`, or in a new `[section]` at the end. Returns the index of the
/// line written and whether it replaced one (else the lines from it on were inserted).
fn set_key(lines: &mut Vec<String>, parts: &[&str], value: &str) -> (usize, bool) {
    let (section, key) = match parts {
        [k] => ("", *k),
        [s, k] => (*s, *k),
        _ => unreachable!("checked by the caller"),
    };
    // Table headers, arrays of tables (`[[terrain.patch]]`) included: their keys belong to
    // them, not to the table above. A comment may follow the header.
    let header = |l: &str| {
        let t = l.trim();
        if !t.starts_with('[') {
            return None;
        }
        let close = t.find(']')?;
        Some(t[..close].trim_matches('[').trim().to_string())
    };
    // Lines inside a multi-line string are text, not keys or headers.
    let mut in_string = vec![false; lines.len()];
    let mut open: Option<&str> = None;
    for (i, l) in lines.iter().enumerate() {
        in_string[i] = open.is_some();
        for quote in ["\"\"\"", "'''"] {
            if open.is_none_or(|q| q == quote) && l.matches(quote).count() % 2 == 1 {
                open = if open.is_some() { None } else { Some(quote) };
            }
        }
    }
    // A line's key with the spaces around its dots removed (`gait . ds` is `gait.ds`).
    let key_of = |l: &str| {
        let t = l.trim_start();
        if t.starts_with('#') {
            return None;
        }
        t.split_once('=').map(|(k, _)| {
            k.split('.')
                .map(|p| p.trim().trim_matches('"'))
                .collect::<Vec<_>>()
                .join(".")
        })
    };
    let dotted = format!("{section}.{key}");
    let mut current = String::new();
    let mut top_end = None;
    let mut section_end = None;
    let mut top_dotted_end = None;
    for i in 0..lines.len() {
        if in_string[i] {
            continue;
        }
        if let Some(h) = header(&lines[i]) {
            if top_end.is_none() {
                top_end = Some(i);
            }
            if current == section && !section.is_empty() && section_end.is_none() {
                section_end = Some(i);
            }
            current = h;
            continue;
        }
        let Some(k) = key_of(&lines[i]) else { continue };
        let hit = if current.is_empty() {
            (section.is_empty() && k == key) || (!section.is_empty() && k == dotted)
        } else {
            current == section && k == key
        };
        if hit {
            let indent = &lines[i][..lines[i].len() - lines[i].trim_start().len()];
            let written_key = if current.is_empty() && !section.is_empty() {
                dotted.clone()
            } else {
                key.to_string()
            };
            lines[i] = format!("{indent}{written_key} = {value}");
            return (i, true);
        }
        if current.is_empty() && !section.is_empty() && k.starts_with(&format!("{section}.")) {
            top_dotted_end = Some(i + 1);
        }
    }
    if !section.is_empty() && current == section && section_end.is_none() {
        section_end = Some(lines.len());
    }
    let top_end = top_end.unwrap_or(lines.len());
    if section.is_empty() {
        lines.insert(top_end, format!("{key} = {value}"));
        return (top_end, false);
    }
    if let Some(at) = section_end {
        lines.insert(at, format!("{key} = {value}"));
        return (at, false);
    }
    if let Some(at) = top_dotted_end {
        lines.insert(at, format!("{dotted} = {value}"));
        return (at, false);
    }
    let at = lines.len();
    lines.push(format!("[{section}]"));
    lines.push(format!("{key} = {value}"));
    (at, false)
}

/// A file's text, or an error naming the file (and, for bytes that are not UTF-8, the line
/// and column of the first one).
pub fn read_text(path: &Path, what: &str) -> Result<String, ScenarioError> {
    let bytes = std::fs::read(path).map_err(|e| {
        let why = if path.is_dir() {
            "is a folder, not a file".to_string()
        } else {
            e.to_string()
        };
        ScenarioError::input(format!("{}: cannot read {what}: {why}", path.display()))
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let b = e.as_bytes();
        let line = b[..at].iter().filter(|&&c| c == b'\n').count() + 1;
        let col = at - b[..at].iter().rposition(|&c| c == b'\n').map_or(0, |p| p + 1) + 1;
        ScenarioError::input(format!(
            "{}: line {line}, column {col}: byte 0x{:02X} is not UTF-8 text: save the {what} as UTF-8",
            path.display(),
            b[at]
        ))
    })
}

fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// A TOML parse or type error as `line N: key: message`.
pub fn toml_error(text: &str, e: &toml::de::Error) -> String {
    let msg = plain_types(e.message().trim_end());
    match e.span() {
        Some(span) => match key_at(text, span.start).or_else(|| header_at(text, span.start)) {
            Some(key) => format!("line {}: {key}: {msg}", line_of(text, span.start)),
            None => format!("line {}: {msg}", line_of(text, span.start)),
        },
        None => msg,
    }
}

/// The table header (`[gait]`, `[[terrain.patch]]`) on the line of byte `offset`, if it is
/// one.
fn header_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?.trim();
    line.starts_with('[').then(|| {
        let end = line.rfind(']').map_or(line.len(), |i| i + 1);
        format!("table {}", &line[..end])
    })
}

/// serde's type names in words a scenario's author uses.
fn plain_types(msg: &str) -> String {
    msg.replace("expected f64", "expected a number")
        .replace("expected i64", "expected a whole number")
        .replace("expected u64", "expected a whole number")
        .replace("expected usize", "expected a whole number")
        .replace("expected u32", "expected a whole number")
}

/// The dotted key whose value sits at byte `offset` of a TOML text: the last table header
/// above it, the key that starts its line, and, inside an inline table on that line, the key
/// just before the offset (`servo.kp.knee`). `None` where the offset is not in a `key = value`
/// line.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = &text[start..];
    let line = &line[..line.find('\n').unwrap_or(line.len())];
    let bare = |s: &str| {
        let s = s.trim().trim_matches('"');
        (!s.is_empty()
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.'))
        .then(|| s.to_string())
    };
    let eq = line.find('=')?;
    let first = bare(&line[..eq])?;
    // Inside an inline table: the last `key =` before the offset.
    let upto = &line[..(offset - start).min(line.len())];
    let inner = upto.rfind('=').filter(|&i| i > eq).and_then(|i| {
        let before = &upto[..i];
        let from = before.rfind(['{', ',']).map_or(0, |j| j + 1);
        bare(&before[from..])
    });
    let mut section = None;
    for l in text[..start].lines().rev() {
        let t = l.trim();
        if t.starts_with('[') {
            section = Some(t.trim_matches(|c| c == '[' || c == ']').trim().to_string());
            break;
        }
    }
    let mut key = match section {
        Some(s) if !s.is_empty() => format!("{s}.{first}"),
        _ => first,
    };
    if let Some(i) = inner {
        key = format!("{key}.{i}");
    }
    Some(key)
}
