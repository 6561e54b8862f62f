//! Scenario file → typed, range-checked inputs for the planner and the simulator.

use std::f64::consts::FRAC_PI_2;

use model::{Patch, RobotModel, Terrain};
use planner::{
    ApexHeight, FootAngle, GaitParams, HipFamily, HipHeight, HipParams, MAX_FOOT_ANGLE_RAD,
    PivotMode, SearchMethod, Stance,
};
use toml::Spanned;

use crate::error::{ScenarioError, num_text};
use crate::file::{LoadedScenario, Num};

/// Everything a run needs, checked.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// Scenario name.
    pub name: String,
    /// The robot.
    pub model: RobotModel,
    /// Walking parameters.
    pub gait: GaitParams,
    /// The ground.
    pub terrain: Terrain,
    /// Simulator settings.
    pub sim: sim::SimConfig,
    /// Time simulated after the plan ends, s.
    pub settle: f64,
    /// Total simulated time, s (`None`: plan duration + settle).
    pub duration: Option<f64>,
    /// Log rate of `/tf`, Hz (`None`: every control tick; the other channels are written every
    /// tick).
    pub log_rate_hz: Option<f64>,
    /// Moving window of the summary's windowed peaks, s.
    pub peak_window_s: f64,
    /// The walking controller's tunables.
    pub control: control::ControlParams,
    /// Control (and log) period, s: the controller ticks every `round(period / dt)` steps.
    pub control_period: f64,
    /// Whether the servo's position target ramps with the commanded speed through a control
    /// tick (`sim.servo_target = "ramp"`) instead of being held (`"hold"`).
    pub servo_ramp: bool,
    /// `search.allow_negative_margin`: run a plan whose planned margin is negative.
    pub allow_negative_margin: bool,
    /// The largest time step the ground contact allows, s (`None`: no sole spheres).
    pub contact_dt_max: Option<f64>,
    /// `[limits]`: the work a run may ask for.
    pub limits: Limits,
    /// `[actuators]`: the actuator of each leg joint kind ([`model::LegJoint`] order), if
    /// assigned.
    pub actuators: [Option<actuator::Actuator>; 6],
    /// Width of the sizing envelope's speed bands, rad/s.
    pub band_width: f64,
}

/// Default width of the torque–speed envelope's speed bands, rad/s.
pub(crate) const DEFAULT_BAND_WIDTH: f64 = 0.5;

/// `[limits]`, resolved: bounds on the work of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Simulator steps of a run, rows of a plan CSV.
    pub max_steps: f64,
    /// Bytes of one MCAP log.
    pub max_log_bytes: f64,
    /// Bytes one run keeps in memory for its statistics.
    pub max_memory_bytes: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_steps: 2.0e6,
            max_log_bytes: 2.0e9,
            max_memory_bytes: 4.0e9,
        }
    }
}

/// Default moving window of the windowed torque and speed peaks, s: 10 ms averages out the
/// single-step contact spikes of a heel strike (0.5–2 ms) and keeps the gait's own content
/// (below 10 Hz); its −3 dB bandwidth is about 44 Hz, that of a geared electric joint's torque
/// response (docs/actuator-sizing.md).
pub(crate) const DEFAULT_PEAK_WINDOW_S: f64 = 0.01;

/// Range checks with messages that name the file, the line, the key and the allowed range.
struct Checker<'a> {
    sc: &'a LoadedScenario,
}

/// An interval bound: value and whether it is included.
#[derive(Clone, Copy)]
enum Bound {
    Open(f64),
    Closed(f64),
    None,
}

impl Checker<'_> {
    /// Where `num` was set (`file: line N`), or the file alone for a default.
    fn at_num(&self, num: &Num) -> String {
        match num {
            Some(s) => self.at(s.span()),
            None => self.sc.source_name.clone(),
        }
    }

    fn at(&self, span: std::ops::Range<usize>) -> String {
        self.sc.place(span.start)
    }

    /// The value of `num` (or `default`), checked against `(lo, hi)`.
    fn num(
        &self,
        key: &str,
        num: &Num,
        default: f64,
        lo: Bound,
        hi: Bound,
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        let Some(s) = num else { return Ok(default) };
        let v = *s.get_ref();
        let ok_lo = match lo {
            Bound::Open(l) => v > l,
            Bound::Closed(l) => v >= l,
            Bound::None => true,
        };
        let ok_hi = match hi {
            Bound::Open(h) => v < h,
            Bound::Closed(h) => v <= h,
            Bound::None => true,
        };
        if v.is_finite() && ok_lo && ok_hi {
            return Ok(v);
        }
        let range = |b: Bound, left: bool| match (b, left) {
            (Bound::Open(x), true) => format!("({x}"),
            (Bound::Closed(x), true) => format!("[{x}"),
            (Bound::None, true) => "(-inf".to_string(),
            (Bound::Open(x), false) => format!("{x})"),
            (Bound::Closed(x), false) => format!("{x}]"),
            (Bound::None, false) => "inf)".to_string(),
        };
        Err(ScenarioError::input(format!(
            "{}: {key} = {v} is out of range: allowed {}, {} {unit}",
            self.at(s.span()),
            range(lo, true),
            range(hi, false)
        )))
    }

    fn int(
        &self,
        key: &str,
        num: &Option<Spanned<i64>>,
        default: usize,
        lo: i64,
        hi: i64,
    ) -> Result<usize, ScenarioError> {
        let Some(s) = num else { return Ok(default) };
        let v = *s.get_ref();
        if v < lo || v > hi {
            return Err(ScenarioError::input(format!(
                "{}: {key} = {v} is out of range: allowed {lo} to {hi}",
                self.at(s.span())
            )));
        }
        Ok(v as usize)
    }

    /// A word from a closed set: `choices` pairs each allowed word with its value; the first
    /// is the default.
    fn word<T: Copy>(
        &self,
        key: &str,
        s: &Option<Spanned<String>>,
        choices: &[(&str, T)],
    ) -> Result<T, ScenarioError> {
        let Some(s) = s else { return Ok(choices[0].1) };
        let v = s.get_ref().as_str();
        match choices.iter().find(|(w, _)| *w == v) {
            Some((_, value)) => Ok(*value),
            None => Err(ScenarioError::input(format!(
                "{}: {key} = \"{v}\" is not allowed: one of {}",
                self.at(s.span()),
                choices
                    .iter()
                    .map(|(w, _)| format!("\"{w}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }
}

/// Loads the robot, applies defaults and checks every range.
pub fn resolve(sc: &LoadedScenario) -> Result<Resolved, ScenarioError> {
    let c = Checker { sc };
    let f = &sc.file;
    let model = match &f.robot.urdf {
        Some(p) => RobotModel::from_urdf_file(sc.base_dir.join(p))?,
        None => RobotModel::default_biped(),
    };
    let gait = resolve_gait(&c, &model)?;
    let terrain = resolve_terrain(&c, &gait)?;
    let sim = resolve_sim(&c, &model)?;
    let (control, rate_hz) = resolve_control(&c, sim.dt)?;
    let s = &f.sim;
    let settle = c.num(
        "sim.settle",
        &s.settle,
        1.0,
        Bound::Closed(0.0),
        Bound::Closed(600.0),
        "s",
    )?;
    let duration = match &s.duration {
        None => None,
        Some(_) => Some(c.num(
            "sim.duration",
            &s.duration,
            0.0,
            Bound::Open(0.0),
            Bound::Closed(3600.0),
            "s",
        )?),
    };
    let log_rate_hz = match &f.output.log_rate_hz {
        None => None,
        Some(_) => Some(c.num(
            "output.log_rate_hz",
            &f.output.log_rate_hz,
            0.0,
            Bound::Open(0.0),
            Bound::Closed(1.0 / sim.dt),
            "Hz (at most 1/dt)",
        )?),
    };
    let limits = resolve_limits(&c)?;
    let actuators = resolve_actuators(&c)?;
    let mut sim = sim;
    if f.actuators.in_dynamics.unwrap_or(true) {
        for (i, a) in sim.armature.iter_mut().enumerate() {
            *a = actuators[i % 6]
                .as_ref()
                .map_or(0.0, |x| x.reflected_inertia());
        }
        // A joint with an armature whose Kd the scenario leaves to the default gets the
        // default tuned to its inertia with the armature.
        let tuned = sim::ServoGains::default_with_armature(&model, sim.dt, &sim.armature);
        for (k, (_, kd)) in f.servo.kd.entries().into_iter().enumerate() {
            for i in [k, k + 6] {
                if kd.is_none() && sim.armature[i] > 0.0 {
                    sim.gains.kd[i] = tuned.kd[i];
                }
            }
        }
    }
    let contact_dt_max = check_contact_step(&c, &model, &sim)?;
    let peak_window_s = c.num(
        "output.peak_window_s",
        &f.output.peak_window_s,
        DEFAULT_PEAK_WINDOW_S,
        Bound::Closed(sim.dt),
        Bound::Closed(1.0),
        "s (at least dt)",
    )?;
    Ok(Resolved {
        name: sc.name().to_string(),
        model,
        gait,
        terrain,
        sim,
        settle,
        duration,
        log_rate_hz,
        peak_window_s,
        control,
        control_period: 1.0 / rate_hz,
        servo_ramp: c.word(
            "sim.servo_target",
            &f.sim.servo_target,
            &[("ramp", true), ("hold", false)],
        )?,
        allow_negative_margin: f.search.allow_negative_margin.unwrap_or(false),
        contact_dt_max,
        limits,
        actuators,
        band_width: c.num(
            "actuators.band_width",
            &f.actuators.band_width,
            DEFAULT_BAND_WIDTH,
            Bound::Open(0.0),
            Bound::Closed(100.0),
            "rad/s",
        )?,
    })
}

/// `[actuators]`: each assigned name looked up in the shipped catalog plus the scenario's
/// `actuators.catalog` file.
fn resolve_actuators(c: &Checker<'_>) -> Result<[Option<actuator::Actuator>; 6], ScenarioError> {
    let a = &c.sc.file.actuators;
    let mut catalog = actuator::Catalog::builtin();
    if let Some(file) = &a.catalog {
        let path = c.sc.base_dir.join(file.get_ref());
        let text = std::fs::read_to_string(&path).map_err(|e| {
            ScenarioError::input(format!(
                "{}: actuators.catalog = \"{}\": cannot read {}: {e}",
                c.at(file.span()),
                file.get_ref(),
                path.display()
            ))
        })?;
        let extra = actuator::Catalog::parse(&text)
            .map_err(|e| ScenarioError::input(format!("{}: {e}", path.display())))?;
        for x in extra.actuator {
            if catalog.get(&x.name).is_some() {
                return Err(ScenarioError::input(format!(
                    "{}: actuator \"{}\" is already in the shipped catalog: give it another name",
                    path.display(),
                    x.name
                )));
            }
            catalog.actuator.push(x);
        }
    }
    let mut out: [Option<actuator::Actuator>; 6] = Default::default();
    for (k, (kind, name)) in a.entries().into_iter().enumerate() {
        let Some(name) = name else { continue };
        match catalog.get(name.get_ref()) {
            Some(x) => out[k] = Some(x.clone()),
            None => {
                return Err(ScenarioError::input(format!(
                    "{}: actuators.{kind} = \"{}\": no such actuator; the catalog has: {}",
                    c.at(name.span()),
                    name.get_ref(),
                    catalog.names().join(", ")
                )));
            }
        }
    }
    Ok(out)
}

/// `[limits]`.
fn resolve_limits(c: &Checker<'_>) -> Result<Limits, ScenarioError> {
    let l = &c.sc.file.limits;
    let d = Limits::default();
    let key = |name: &str, num: &Num, default: f64, unit: &str| {
        c.num(
            name,
            num,
            default,
            Bound::Closed(1.0),
            Bound::Closed(1e15),
            unit,
        )
    };
    Ok(Limits {
        max_steps: key("limits.max_steps", &l.max_steps, d.max_steps, "steps")?,
        max_log_bytes: key(
            "limits.max_log_bytes",
            &l.max_log_bytes,
            d.max_log_bytes,
            "bytes",
        )?,
        max_memory_bytes: key(
            "limits.max_memory_bytes",
            &l.max_memory_bytes,
            d.max_memory_bytes,
            "bytes",
        )?,
    })
}

/// `[contact]`'s sole: the layer (default) with its modulus, thickness and grid, or the URDF's
/// spheres. A key of the other sole is refused rather than ignored.
fn resolve_sole(
    c: &Checker<'_>,
    k: &crate::file::ContactSection,
) -> Result<sim::Sole, ScenarioError> {
    #[derive(Clone, Copy)]
    enum Kind {
        Layer,
        Spheres,
    }
    let kind = c.word(
        "contact.sole",
        &k.sole,
        &[("spheres", Kind::Spheres), ("layer", Kind::Layer)],
    )?;
    let sphere_keys = [
        ("contact.law", k.law.as_ref().map(|s| s.span())),
        ("contact.e_m", k.e_m.as_ref().map(|s| s.span())),
        ("contact.k_f", k.k_f.as_ref().map(|s| s.span())),
        ("contact.d_f", k.d_f.as_ref().map(|s| s.span())),
    ];
    let layer_keys = [
        (
            "contact.layer_modulus",
            k.layer_modulus.as_ref().map(|s| s.span()),
        ),
        (
            "contact.layer_thickness",
            k.layer_thickness.as_ref().map(|s| s.span()),
        ),
        (
            "contact.layer_retardation",
            k.layer_retardation.as_ref().map(|s| s.span()),
        ),
        ("contact.layer_nx", k.layer_nx.as_ref().map(|s| s.span())),
        ("contact.layer_ny", k.layer_ny.as_ref().map(|s| s.span())),
    ];
    let (other, this, set): (&[_], _, _) = match kind {
        Kind::Layer => (&sphere_keys, "\"layer\"", "contact.sole = \"spheres\""),
        Kind::Spheres => (&layer_keys, "\"spheres\"", "contact.sole = \"layer\""),
    };
    if let Some((key, Some(span))) = other.iter().find(|(_, s)| s.is_some()) {
        return Err(ScenarioError::input(format!(
            "{}: {key} does not apply to contact.sole = {this}: set {set} to use it (docs/contact.md)",
            c.at(span.clone())
        )));
    }
    if let Kind::Spheres = kind {
        return Ok(sim::Sole::Spheres);
    }
    let d = sim::LayerSole::default();
    let modulus = c.num(
        "contact.layer_modulus",
        &k.layer_modulus,
        d.modulus,
        Bound::Open(0.0),
        Bound::Closed(1e11),
        "Pa",
    )?;
    let thickness = c.num(
        "contact.layer_thickness",
        &k.layer_thickness,
        d.thickness,
        Bound::Open(0.0),
        Bound::Closed(0.1),
        "m",
    )?;
    let retardation = c.num(
        "contact.layer_retardation",
        &k.layer_retardation,
        d.retardation,
        Bound::Closed(0.0),
        Bound::Closed(1.0),
        "s",
    )?;
    let mut grid = [d.nx, d.ny];
    for (slot, key, num) in [
        (0, "contact.layer_nx", &k.layer_nx),
        (1, "contact.layer_ny", &k.layer_ny),
    ] {
        let n = c.int(key, num, grid[slot], 3, 51)?;
        if n % 2 == 0 {
            let span = num.as_ref().map(|s| s.span()).unwrap_or(0..0);
            return Err(ScenarioError::input(format!(
                "{}: {key} = {n} is not allowed: an odd number of points from 3 to 51 (Simpson's rule)",
                c.at(span)
            )));
        }
        grid[slot] = n;
    }
    Ok(sim::Sole::Layer(sim::LayerSole {
        thickness,
        modulus,
        retardation,
        nx: grid[0],
        ny: grid[1],
    }))
}

/// `sim.dt` against the ground contact (`sim::contact_step_limit`): refused when the step
/// cannot resolve the sole's contact oscillation, unless `sim.check_contact_step = false`.
/// Returns the largest allowed step.
fn check_contact_step(
    c: &Checker<'_>,
    model: &RobotModel,
    cfg: &sim::SimConfig,
) -> Result<Option<f64>, ScenarioError> {
    let Some(lim) = sim::contact_step_limit(model, &cfg.contact, cfg.gravity) else {
        return Ok(None);
    };
    let f = &c.sc.file;
    if cfg.dt <= lim.dt_max_s || f.sim.check_contact_step == Some(false) {
        return Ok(Some(lim.dt_max_s));
    }
    let law = match (cfg.contact.sole, cfg.contact.model) {
        (sim::Sole::Layer(l), _) => format!(
            "contact.layer_modulus = {} Pa over contact.layer_thickness = {} m",
            num_text(l.modulus),
            num_text(l.thickness)
        ),
        (sim::Sole::Spheres, sim::NormalLaw::Hertz) => {
            format!("contact.e_m = {} Pa", num_text(cfg.contact.e_m))
        }
        (sim::Sole::Spheres, sim::NormalLaw::SpringDamper { k, .. }) => {
            format!("contact.k_f = {} N/m", num_text(k))
        }
    };
    Err(ScenarioError::input(format!(
        "{}: sim.dt = {} s is too large for the ground contact: with {law} the foot pressed flat on its {} sole points (the weight on it, {:.0} N each) has a normal stiffness of {:.3e} N/m and rings at {:.0} rad/s, a period of {:.3} ms, which a step must resolve in {} steps: set sim.dt <= {:.3e} s (or sim.check_contact_step = false to run it anyway; docs/contact.md)",
        c.at_num(&f.sim.dt),
        num_text(cfg.dt),
        lim.points,
        lim.load_n,
        lim.stiffness_n_m,
        lim.omega_rad_s,
        lim.period_s * 1e3,
        sim::STEPS_PER_CONTACT_PERIOD,
        lim.dt_max_s
    )))
}

fn resolve_control(
    c: &Checker<'_>,
    dt: f64,
) -> Result<(control::ControlParams, f64), ScenarioError> {
    let k = &c.sc.file.control;
    let d = control::ControlParams::default();
    let rate_hz = c.num(
        "control.rate_hz",
        &k.rate_hz,
        1000.0,
        Bound::Closed(10.0),
        Bound::Closed(1.0 / dt),
        "Hz (at most 1/dt)",
    )?;
    let p = control::ControlParams {
        enabled: k.stabilizer.unwrap_or(d.enabled),
        foot_placement: k.foot_placement.unwrap_or(d.foot_placement),
        landing_height: k.landing_height.unwrap_or(d.landing_height),
        pivot_guard: k.pivot_guard.unwrap_or(d.pivot_guard),
        feedforward: k.feedforward.unwrap_or(d.feedforward),
        k_dcm: c.num(
            "control.k_dcm",
            &k.k_dcm,
            d.k_dcm,
            Bound::Closed(0.0),
            Bound::Closed(20.0),
            "",
        )?,
        k_zmp: c.num(
            "control.k_zmp",
            &k.k_zmp,
            d.k_zmp,
            Bound::Closed(0.0),
            Bound::Closed(200.0),
            "1/s",
        )?,
        clearance: c.num(
            "control.clearance",
            &k.clearance,
            d.clearance,
            Bound::Closed(0.0),
            Bound::Closed(0.1),
            "m",
        )?,
        k_com: c.num(
            "control.k_com",
            &k.k_com,
            d.k_com,
            Bound::Closed(0.0),
            Bound::Closed(100.0),
            "1/s",
        )?,
        leak_time: c.num(
            "control.leak_time",
            &k.leak_time,
            d.leak_time,
            Bound::Open(0.0),
            Bound::Closed(1000.0),
            "s",
        )?,
        max_offset: c.num(
            "control.max_offset",
            &k.max_offset,
            d.max_offset,
            Bound::Closed(0.0),
            Bound::Closed(0.3),
            "m",
        )?,
        k_att: c.num(
            "control.k_att",
            &k.k_att,
            d.k_att,
            Bound::Closed(-10.0),
            Bound::Closed(10.0),
            "rad/rad",
        )?,
        zmp_inset: c.num(
            "control.zmp_inset",
            &k.zmp_inset,
            d.zmp_inset,
            Bound::Closed(0.0),
            Bound::Closed(0.1),
            "m",
        )?,
        rate_feed: c.num(
            "control.rate_feed",
            &k.rate_feed,
            d.rate_feed,
            Bound::Closed(0.0),
            Bound::Closed(1.0),
            "",
        )?,
    };
    Ok((p, rate_hz))
}

fn resolve_gait(c: &Checker<'_>, model: &RobotModel) -> Result<GaitParams, ScenarioError> {
    let g = &c.sc.file.gait;
    let mut p = GaitParams::for_model(model);
    let reach = model.legs[0].reach().min(model.legs[1].reach());
    p.start_stance = c.word(
        "gait.start_stance",
        &g.start_stance,
        &[
            ("together", Stance::FeetTogether),
            ("apart", Stance::FeetApart),
        ],
    )?;
    // The planner owns the rule; its range is checked here with the file, line and key.
    let min_steps = planner::min_steps(p.start_stance);
    p.steps = c.int(
        "gait.steps",
        &g.steps,
        p.steps.max(min_steps),
        min_steps as i64,
        1000,
    )?;
    p.ds = c.num(
        "gait.ds",
        &g.ds,
        p.ds,
        Bound::Closed(0.0),
        Bound::Open(2.0 * reach),
        "m (less than twice the leg reach)",
    )?;
    p.tc = c.num(
        "gait.tc",
        &g.tc,
        p.tc,
        Bound::Open(0.0),
        Bound::Closed(10.0),
        "s",
    )?;
    p.td = c.num(
        "gait.td",
        &g.td,
        p.td,
        Bound::Open(0.0),
        Bound::Open(p.tc),
        "s (0 < td < tc)",
    )?;
    p.tm = c.num(
        "gait.tm",
        &g.tm,
        p.tm.clamp(p.td + 1e-3, p.tc - 1e-3),
        Bound::Open(p.td),
        Bound::Open(p.tc),
        "s (the apex lies inside the swing, td < tm < tc)",
    )?;
    resolve_swing_foot(c, model, &mut p)?;
    resolve_hip(c, model, &mut p)?;
    resolve_search(c, &mut p)?;
    Ok(p)
}

/// The foot's motion: the foot angles at toe-off and heel contact (q_b, q_f), the apex's place
/// and height (L_ao, H_ao), and how the swing is splined.
fn resolve_swing_foot(
    c: &Checker<'_>,
    model: &RobotModel,
    p: &mut GaitParams,
) -> Result<(), ScenarioError> {
    let g = &c.sc.file.gait;
    let reach = model.legs[0].reach().min(model.legs[1].reach());
    p.q_b = c.num(
        "gait.q_b",
        &g.q_b,
        p.q_b,
        Bound::Open(-MAX_FOOT_ANGLE_RAD),
        Bound::Open(MAX_FOOT_ANGLE_RAD),
        "rad (|q_b| < 1.5, the planner's limit)",
    )?;
    p.q_f = c.num(
        "gait.q_f",
        &g.q_f,
        p.q_f,
        Bound::Open(-MAX_FOOT_ANGLE_RAD),
        Bound::Open(MAX_FOOT_ANGLE_RAD),
        "rad (|q_f| < 1.5, the planner's limit)",
    )?;
    p.l_ao = c.num(
        "gait.l_ao",
        &g.l_ao,
        p.l_ao,
        Bound::Open(0.0),
        Bound::Open(2.0 * p.ds.max(1e-9)),
        "m (inside the stride, 0 < l_ao < 2 ds)",
    )?;
    let sole = model.soles[0];
    p.apex = c.word(
        "gait.apex",
        &g.apex,
        &[
            ("ankle", ApexHeight::Ankle),
            ("sole_clearance", ApexHeight::SoleClearance),
        ],
    )?;
    p.pivot = c.word(
        "gait.pivot",
        &g.pivot,
        &[
            ("splined", PivotMode::Splined),
            ("fixed", PivotMode::FixedPivot),
        ],
    )?;
    p.foot_angle = c.word(
        "gait.foot_angle",
        &g.foot_angle,
        &[
            ("paper", FootAngle::Paper),
            ("apex_knot", FootAngle::ApexKnot),
        ],
    )?;
    p.h_ao = match p.apex {
        ApexHeight::Ankle => c.num(
            "gait.h_ao",
            &g.h_ao,
            p.h_ao,
            Bound::Open(sole.l_an),
            Bound::Closed(reach),
            "m (an ankle apex must be higher than the ankle height l_an; for a small H_ao set apex = \"sole_clearance\")",
        )?,
        ApexHeight::SoleClearance => c.num(
            "gait.h_ao",
            &g.h_ao,
            p.h_ao,
            Bound::Open(0.0),
            Bound::Closed(reach - sole.l_an),
            "m (sole clearance at the apex)",
        )?,
    };
    Ok(())
}

/// The hip: its height range (H_hmin, H_hmax), the lateral distance of the feet, how the
/// height is chosen.
fn resolve_hip(
    c: &Checker<'_>,
    model: &RobotModel,
    p: &mut GaitParams,
) -> Result<(), ScenarioError> {
    let g = &c.sc.file.gait;
    let reach = model.legs[0].reach().min(model.legs[1].reach());
    let sole = model.soles[0];
    let com = model.trunk_com_height();
    let max_hip = com + reach + sole.l_an;
    p.h_hmax = c.num(
        "gait.h_hmax",
        &g.h_hmax,
        p.h_hmax,
        Bound::Open(com + sole.l_an),
        Bound::Closed(max_hip),
        "m (trunk mass-centre height the stretched leg can reach)",
    )?;
    p.h_hmin = c.num(
        "gait.h_hmin",
        &g.h_hmin,
        p.h_hmin.min(p.h_hmax),
        Bound::Open(com + sole.l_an),
        Bound::Closed(p.h_hmax),
        "m (at most h_hmax)",
    )?;
    p.step_width = c.num(
        "gait.step_width",
        &g.step_width,
        p.step_width,
        Bound::Closed(0.0),
        Bound::Closed(1.0),
        "m",
    )?;
    let auto = HipHeight::Auto {
        min_h_hmax: com + sole.l_an + 0.05,
        max_h_hmax: p.h_hmax,
        resolution: 0.002,
    };
    p.hip_height = c.word(
        "gait.hip_height",
        &g.hip_height,
        &[("fixed", HipHeight::Fixed), ("auto", auto)],
    )?;
    Ok(())
}

/// The hip-motion search (eqs. 11–12): method and grid resolution.
fn resolve_search(c: &Checker<'_>, p: &mut GaitParams) -> Result<(), ScenarioError> {
    let s = &c.sc.file.search;
    p.search.method = c.word(
        "search.method",
        &s.method,
        &[
            ("refined", SearchMethod::CoarseToFine),
            ("exhaustive", SearchMethod::Exhaustive),
        ],
    )?;
    p.search.family = c.word(
        "search.family",
        &s.family,
        &[
            ("paper", HipFamily::Paper),
            ("lateral_mid_knot", HipFamily::LateralMidKnot),
        ],
    )?;
    // The grid spans (0, ds/2) per axis: bound its size so a typo cannot ask for 10^12 plans.
    let min_res = p.ds / 2.0 / 200.0;
    let r = c.num(
        "search.resolution",
        &s.resolution,
        p.search.resolution_x.max(min_res),
        Bound::Closed(min_res),
        Bound::Closed(p.ds.max(1e-6)),
        "m (at most 200 grid points per parameter)",
    )?;
    p.search.resolution_x = r;
    p.search.resolution_y = r;
    resolve_fixed_hip(c, p)
}

/// `search.x_sd`, `x_ed`, `y_sd`, `y_ed` (and `y_ms` with the mid-knot family): hip parameters
/// given instead of searched, inside the ranges of eq. (11) and its lateral analogue.
fn resolve_fixed_hip(c: &Checker<'_>, p: &mut GaitParams) -> Result<(), ScenarioError> {
    let s = &c.sc.file.search;
    let mid_knot = p.search.family == HipFamily::LateralMidKnot;
    let keys: [(&str, &Num, f64); 5] = [
        ("search.x_sd", &s.x_sd, 0.5 * p.ds),
        ("search.x_ed", &s.x_ed, 0.5 * p.ds),
        ("search.y_sd", &s.y_sd, 0.5 * p.step_width),
        ("search.y_ed", &s.y_ed, 0.5 * p.step_width),
        ("search.y_ms", &s.y_ms, 0.5 * p.step_width),
    ];
    let needed = if mid_knot { 5 } else { 4 };
    let given = keys.iter().filter(|k| k.1.is_some()).count();
    if given == 0 {
        return Ok(());
    }
    if let (false, Some(y)) = (mid_knot, &s.y_ms) {
        return Err(ScenarioError::input(format!(
            "{}: search.y_ms is a parameter of the mid-knot family: set search.family = \"lateral_mid_knot\" or remove it",
            c.at(y.span())
        )));
    }
    if given < needed {
        let missing: Vec<&str> = keys[..needed]
            .iter()
            .filter(|k| k.1.is_none())
            .map(|k| k.0)
            .collect();
        return Err(ScenarioError::input(format!(
            "{}: fixed hip parameters need all of {} (the search is skipped only when every one is given); missing {}",
            c.sc.source_name,
            keys[..needed]
                .iter()
                .map(|k| k.0)
                .collect::<Vec<_>>()
                .join(", "),
            missing.join(", ")
        )));
    }
    let mut v = [0.0; 5];
    for (i, (key, num, upper)) in keys[..needed].iter().enumerate() {
        let (lower, unit) = match i {
            0 | 1 => (0.0, "m (0 < x < ds/2, eq. 11)"),
            2 | 3 => (0.0, "m (0 < y < step_width/2)"),
            _ => (
                -upper,
                "m (|y_ms| < step_width/2; negative: outside the ankle)",
            ),
        };
        v[i] = c.num(key, num, 0.0, Bound::Open(lower), Bound::Open(*upper), unit)?;
    }
    p.search.fixed = Some(HipParams {
        x_sd: v[0],
        x_ed: v[1],
        y_sd: v[2],
        y_ed: v[3],
        y_ms: mid_knot.then_some(v[4]),
    });
    Ok(())
}

/// Half the width of the ground the terrain builders lay down, m (y from −1 to 1).
const HALF_WIDTH: f64 = 1.0;

fn resolve_terrain(c: &Checker<'_>, gait: &GaitParams) -> Result<Terrain, ScenarioError> {
    #[derive(Clone, Copy)]
    enum Kind {
        Flat,
        Slopes,
        Stairs,
        Patches,
    }
    let t = &c.sc.file.terrain;
    let kinds = [
        ("flat", Kind::Flat),
        ("slopes", Kind::Slopes),
        ("stairs", Kind::Stairs),
        ("patches", Kind::Patches),
    ];
    let mut terrain = match c.word("terrain.kind", &t.kind, &kinds)? {
        Kind::Slopes => Terrain {
            patches: slope_wedges(c, gait)?,
        },
        Kind::Stairs => stairs(c, gait)?,
        // `[[terrain.patch]]` entries add to any kind; "patches" is a floor with only those.
        Kind::Flat | Kind::Patches => Terrain::flat(),
    };
    for (i, p) in t.patch.iter().enumerate() {
        terrain.patches.push(patch(c, i, p)?);
    }
    Ok(terrain)
}

/// Ankle x of every foothold of one foot: feet together, both start at 0; the right foot then
/// steps to D_s, 3 D_s, …, the left to 2 D_s, 4 D_s, …; the last step is a half step. Feet
/// apart: the right foot starts at 0, the left at D_s, then every foot moves 2 D_s.
fn footholds(gait: &GaitParams, left: bool) -> Vec<f64> {
    let (first_right, first_left) = match gait.start_stance {
        Stance::FeetTogether => (1i64, 2i64),
        Stance::FeetApart => (0, 1),
    };
    let mut xs = Vec::new();
    if gait.start_stance == Stance::FeetTogether {
        xs.push(0.0);
    }
    let mut k = if left { first_left } else { first_right };
    while k <= gait.steps as i64 + 1 {
        xs.push(k as f64 * gait.ds);
        k += 2;
    }
    xs
}

/// `terrain.kind = "slopes"` (Fig. 6): a sloped wedge under every foothold of each foot, none
/// elsewhere, so a swinging foot never passes over a wedge it does not step on. Each wedge
/// rises from the floor at its low edge (it never dips below the floor, so leaving it is no
/// step up) and is centred on the foothold's ankle x.
fn slope_wedges(c: &Checker<'_>, gait: &GaitParams) -> Result<Vec<Patch>, ScenarioError> {
    let t = &c.sc.file.terrain;
    let lim = Bound::Open(FRAC_PI_2 / 2.0);
    let neg = Bound::Open(-FRAC_PI_2 / 2.0);
    let unit = "rad (|slope| < pi/4)";
    let left = c.num("terrain.left_slope", &t.left_slope, 0.2, neg, lim, unit)?;
    let right = c.num("terrain.right_slope", &t.right_slope, -0.2, neg, lim, unit)?;
    let len = c.num(
        "terrain.patch_length",
        &t.patch_length,
        0.3,
        Bound::Open(0.0),
        Bound::Closed(gait.ds.max(1e-6) * 2.0),
        "m",
    )?;
    let mut wedges = Vec::new();
    let sides = [
        (left, 0.0, HALF_WIDTH, true),
        (right, -HALF_WIDTH, 0.0, false),
    ];
    for (slope, y_min, y_max, is_left) in sides {
        for xc in footholds(gait, is_left) {
            let (x_min, x_max) = (xc - len / 2.0, xc + len / 2.0);
            // The low edge is at floor level.
            let x_ref = if slope >= 0.0 { x_min } else { x_max };
            wedges.push(Patch {
                x_min,
                x_max,
                y_min,
                y_max,
                z0: 0.0,
                x_ref,
                slope,
            });
        }
    }
    Ok(wedges)
}

/// `terrain.kind = "stairs"`: `count` steps of `rise` every `tread` from `x_start`.
fn stairs(c: &Checker<'_>, gait: &GaitParams) -> Result<Terrain, ScenarioError> {
    let t = &c.sc.file.terrain;
    let x_start = c.num(
        "terrain.x_start",
        &t.x_start,
        0.25,
        Bound::None,
        Bound::None,
        "m",
    )?;
    let tread = c.num(
        "terrain.tread",
        &t.tread,
        gait.ds,
        Bound::Open(0.0),
        Bound::Closed(5.0),
        "m",
    )?;
    let rise = c.num(
        "terrain.rise",
        &t.rise,
        0.05,
        Bound::Closed(-0.5),
        Bound::Closed(0.5),
        "m",
    )?;
    let count = c.int("terrain.count", &t.count, 4, 1, 1000)?;
    Ok(Terrain::stairs(
        x_start, tread, rise, count, 10.0, HALF_WIDTH,
    ))
}

/// One `[[terrain.patch]]` entry (index `i`).
fn patch(c: &Checker<'_>, i: usize, p: &crate::file::PatchSection) -> Result<Patch, ScenarioError> {
    let key = |k: &str| format!("terrain.patch[{i}].{k}");
    let x_min = c.num(
        &key("x_min"),
        &Some(p.x_min.clone()),
        0.0,
        Bound::None,
        Bound::None,
        "m",
    )?;
    let x_max = c.num(
        &key("x_max"),
        &Some(p.x_max.clone()),
        0.0,
        Bound::Open(x_min),
        Bound::None,
        "m (greater than x_min)",
    )?;
    let y_min = c.num(
        &key("y_min"),
        &p.y_min,
        -HALF_WIDTH,
        Bound::None,
        Bound::None,
        "m",
    )?;
    let y_max = c.num(
        &key("y_max"),
        &p.y_max,
        HALF_WIDTH,
        Bound::Open(y_min),
        Bound::None,
        "m (greater than y_min)",
    )?;
    let z0 = c.num(
        &key("z0"),
        &Some(p.z0.clone()),
        0.0,
        Bound::Closed(-1.0),
        Bound::Closed(1.0),
        "m",
    )?;
    let x_ref = c.num(
        &key("x_ref"),
        &p.x_ref,
        x_min,
        Bound::None,
        Bound::None,
        "m",
    )?;
    let slope = c.num(
        &key("slope"),
        &p.slope,
        0.0,
        Bound::Open(-FRAC_PI_2 / 2.0),
        Bound::Open(FRAC_PI_2 / 2.0),
        "rad",
    )?;
    Ok(Patch {
        x_min,
        x_max,
        y_min,
        y_max,
        z0,
        x_ref,
        slope,
    })
}

fn resolve_sim(c: &Checker<'_>, model: &RobotModel) -> Result<sim::SimConfig, ScenarioError> {
    let f = &c.sc.file;
    let mut cfg = sim::SimConfig::default_for(model);
    cfg.dt = c.num(
        "sim.dt",
        &f.sim.dt,
        sim::DEFAULT_DT,
        Bound::Open(0.0),
        Bound::Closed(0.01),
        "s",
    )?;
    cfg.gains = sim::ServoGains::default_for(model, cfg.dt);
    cfg.servo = c.word(
        "sim.servo",
        &f.sim.servo,
        &[
            ("explicit", sim::ServoMode::Explicit),
            ("implicit", sim::ServoMode::Implicit),
        ],
    )?;
    cfg.effort_limit = c.word(
        "sim.effort_limit",
        &f.sim.effort_limit,
        &[
            ("clip", sim::EffortLimit::Clip),
            ("report", sim::EffortLimit::Report),
        ],
    )?;
    // Unset: the simulator's own default (`sim::Engine::default`), not the first word.
    if f.sim.engine.is_some() {
        cfg.engine = c.word("sim.engine", &f.sim.engine, &sim::Engine::NAMED)?;
    }
    let k = &f.contact;
    let d = cfg.contact;
    cfg.contact.e_m = c.num(
        "contact.e_m",
        &k.e_m,
        d.e_m,
        Bound::Open(0.0),
        Bound::Closed(1e12),
        "Pa",
    )?;
    cfg.contact.cr = c.num(
        "contact.cr",
        &k.cr,
        d.cr,
        Bound::Closed(0.0),
        Bound::Closed(1.0),
        "",
    )?;
    cfg.contact.v_t = c.num(
        "contact.v_t",
        &k.v_t,
        d.v_t,
        Bound::Open(0.0),
        Bound::Closed(100.0),
        "m/s",
    )?;
    cfg.contact.mu = c.num(
        "contact.mu",
        &k.mu,
        d.mu,
        Bound::Open(0.0),
        Bound::Closed(10.0),
        "",
    )?;
    #[derive(Clone, Copy)]
    enum Law {
        Hertz,
        SpringDamper,
    }
    let law = [("hertz", Law::Hertz), ("spring_damper", Law::SpringDamper)];
    match c.word("contact.law", &k.law, &law)? {
        Law::SpringDamper => {
            let kf = c.num(
                "contact.k_f",
                &k.k_f,
                1.0e5,
                Bound::Open(0.0),
                Bound::Closed(1e10),
                "N/m",
            )?;
            let df = c.num(
                "contact.d_f",
                &k.d_f,
                1.0e3,
                Bound::Closed(0.0),
                Bound::Closed(1e8),
                "N s/m",
            )?;
            cfg.contact.model = sim::NormalLaw::SpringDamper { k: kf, d: df };
        }
        Law::Hertz => cfg.contact.model = sim::NormalLaw::Hertz,
    }
    cfg.contact.sole = resolve_sole(c, k)?;
    for (table, gains, key) in [
        (&f.servo.kp, &mut cfg.gains.kp, "servo.kp"),
        (&f.servo.kd, &mut cfg.gains.kd, "servo.kd"),
    ] {
        for (k, (name, num)) in table.entries().into_iter().enumerate() {
            if num.is_some() {
                // The explicit servo is stable only for Kd < 2 I / dt (I: the distal inertia
                // about the joint axis); the implicit servo has no such bound.
                let inertia = sim::joint_inertia(model, k).min(sim::joint_inertia(model, k + 6));
                let (hi, unit) = match (key, cfg.servo) {
                    ("servo.kd", sim::ServoMode::Explicit) => (
                        Bound::Open(2.0 * inertia / cfg.dt),
                        "N m s/rad (Kd < 2 I / dt for the explicit servo)",
                    ),
                    ("servo.kd", _) => (Bound::Closed(1e6), "N m s/rad"),
                    _ => (Bound::Closed(1e6), "N m/rad"),
                };
                let v = c.num(
                    &format!("{key}.{name}"),
                    num,
                    0.0,
                    Bound::Closed(0.0),
                    hi,
                    unit,
                )?;
                gains[k] = v;
                gains[k + 6] = v;
            }
        }
    }
    Ok(cfg)
}
