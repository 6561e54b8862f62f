//! `gaitlab claims`: a paper's claims checked on one fixed metric set, with the verdict's
//! robustness to the time step, the engine, the ground's stiffness, the peak window and the
//! stabiliser (`docs/actuator-sizing.md`).
//!
//! A claims file names studies (sweep or scenario files), variants (changes applied to every
//! case of every study: a time-step factor, a stiffness factor, scenario keys) and claims. Each
//! claim is one comparison between cases, stated before anything runs; it is evaluated on
//! every metric of the fixed set ([`Metric`]) for the first variant (the baseline) and on the
//! headline metric ([`Metric::Steady`]) for every other variant. The runs are sweeps kept
//! under `runs/<variant>/<study>/`, so a stopped comparison resumes where it stopped.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use harness::{HarnessError, Summary};
use model::JOINT_NAMES;
use serde::{Deserialize, Serialize};

use crate::sweep::{Sweep, SweepOptions, run_sweep};

/// The relative difference below which two figures count as equal, by default: 4 %, above
/// the studies' time-step tolerance (knee figures within 3.8 % of the converged step at the
/// studies' 0.25 ms, `docs/performance.md`).
pub const DEFAULT_TOLERANCE: f64 = 0.04;
/// The relative difference within which figures are "almost similar", by default: 10 %.
pub const DEFAULT_SIMILAR: f64 = 0.10;

/// One figure of the fixed metric set, for a joint quantity (torque, speed, power).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// The headline: the peak of the moving-window mean (`output.peak_window_s`, 10 ms) over
    /// the plan's steady steps, the periodic gait.
    Steady,
    /// The same windowed peak over the whole run (start, steps, stop, standing).
    Whole,
    /// The raw peak over the whole run, every simulator step.
    Raw,
    /// Over the steady steps: the RMS torque (the thermal figure) or the mean motoring power;
    /// none for a speed.
    Rms,
}

impl Metric {
    /// The set, in the table's order.
    pub const ALL: [Metric; 4] = [Metric::Steady, Metric::Whole, Metric::Raw, Metric::Rms];

    fn label(self) -> &'static str {
        match self {
            Metric::Steady => "steady windowed peak",
            Metric::Whole => "whole-run windowed peak",
            Metric::Raw => "whole-run raw peak",
            Metric::Rms => "steady RMS / mean",
        }
    }
}

/// What a claim compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    Torque,
    Speed,
    Power,
    /// A figure of the whole run (`Summary` or the plan), the same in every metric.
    Scalar(Scalar),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    MarginPlanned,
    MarginMeasured,
    ZmpRms,
    WorkPerStep,
    HipHeight,
    KneeBend,
    FootAngleError,
    NotHeelFirst,
    NotToeLast,
}

const SCALARS: [(&str, Scalar); 9] = [
    ("min_margin_planned_m", Scalar::MarginPlanned),
    ("min_margin_measured_m", Scalar::MarginMeasured),
    ("zmp_rms_error_m", Scalar::ZmpRms),
    ("positive_work_per_step_j", Scalar::WorkPerStep),
    ("plan_hip_height_max_m", Scalar::HipHeight),
    ("plan_knee_bend_max_rad", Scalar::KneeBend),
    ("foot_angle_error_max_rad", Scalar::FootAngleError),
    ("touchdowns_not_heel_first", Scalar::NotHeelFirst),
    ("liftoffs_not_toe_last", Scalar::NotToeLast),
];

impl Quantity {
    fn parse(s: &str) -> Option<Quantity> {
        match s {
            "torque" => Some(Quantity::Torque),
            "speed" => Some(Quantity::Speed),
            "power" => Some(Quantity::Power),
            _ => SCALARS
                .iter()
                .find(|(n, _)| *n == s)
                .map(|(_, k)| Quantity::Scalar(*k)),
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Quantity::Torque => "N m",
            Quantity::Speed => "rad/s",
            Quantity::Power => "W",
            Quantity::Scalar(Scalar::WorkPerStep) => "J",
            Quantity::Scalar(Scalar::KneeBend | Scalar::FootAngleError) => "rad",
            Quantity::Scalar(Scalar::NotHeelFirst | Scalar::NotToeLast) => "",
            Quantity::Scalar(_) => "mm",
        }
    }

    /// The value as shown (lengths in mm).
    fn shown(self, v: f64) -> f64 {
        match self {
            Quantity::Scalar(
                Scalar::WorkPerStep
                | Scalar::KneeBend
                | Scalar::FootAngleError
                | Scalar::NotHeelFirst
                | Scalar::NotToeLast,
            ) => v,
            Quantity::Scalar(_) => 1e3 * v,
            _ => v,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ClaimsFile {
    name: Option<String>,
    description: Option<String>,
    tolerance: Option<f64>,
    similar: Option<f64>,
    studies: BTreeMap<String, StudyFile>,
    #[serde(default)]
    variant: Vec<VariantFile>,
    #[serde(default)]
    claim: Vec<ClaimFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    sweep: Option<PathBuf>,
    scenario: Option<PathBuf>,
    /// Scenario keys set in every case of this study (dotted keys), before any variant.
    set: Option<toml::Table>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct VariantFile {
    id: String,
    label: String,
    dt_scale: Option<f64>,
    stiffness_scale: Option<f64>,
    set: Option<toml::Table>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ClaimFile {
    id: String,
    figure: String,
    paper: String,
    kind: String,
    quantities: Option<Vec<String>>,
    joints: Option<Vec<String>>,
    case: Option<String>,
    than: Option<Vec<String>>,
    at_least: Option<usize>,
    abs_tol: Option<f64>,
    threshold: Option<f64>,
    why: Option<String>,
    note: Option<String>,
}

/// A case named `study:cNNNN`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct CaseRef {
    study: String,
    id: String,
}

impl CaseRef {
    fn text(&self) -> String {
        format!("{}:{}", self.study, self.id)
    }
}

#[derive(Debug, Clone)]
enum Kind {
    /// `case` needs more than each of `than`, on every joint named (or the scalar).
    More,
    /// `case` needs more than `than[0]` on at least `at_least` of the joints.
    CountMore(usize),
    /// Every figure of `case` within the "similar" tolerance of `than[0]`.
    Similar,
    /// Every scalar named is above the threshold in `case`.
    Above(f64),
    /// Every scalar named is at most the threshold in `case`.
    Below(f64),
    /// Not compared, with the reason.
    NotCompared(String),
}

#[derive(Debug, Clone)]
struct Claim {
    id: String,
    figure: String,
    paper: String,
    kind: Kind,
    quantities: Vec<Quantity>,
    joints: Vec<String>,
    case: Option<CaseRef>,
    than: Vec<CaseRef>,
    abs_tol: Option<f64>,
    note: Option<String>,
}

/// A variant: what is changed in every case.
#[derive(Debug, Clone)]
pub struct Variant {
    /// Folder name under `runs/`.
    pub id: String,
    /// Column label.
    pub label: String,
    dt_scale: Option<f64>,
    stiffness_scale: Option<f64>,
    set: Vec<(String, toml::Value)>,
}

/// A claims file read and checked: every study loaded, every claim's cases and joints known.
#[derive(Debug, Clone)]
pub struct Claims {
    /// Title.
    pub name: String,
    description: String,
    source_name: String,
    tolerance: f64,
    similar: f64,
    studies: BTreeMap<String, Sweep>,
    /// Variants; the first is the baseline.
    pub variants: Vec<Variant>,
    claims: Vec<Claim>,
}

fn bad(src: &str, what: impl std::fmt::Display) -> HarnessError {
    HarnessError::input(format!("{src}: {what}"))
}

impl Claims {
    /// Reads a claims file; its study files are read relative to it.
    pub fn from_file(path: &Path) -> Result<Claims, HarnessError> {
        let src = path.display().to_string();
        let text = harness::read_text(path, "claims file")?;
        let f: ClaimsFile =
            toml::from_str(&text).map_err(|e| bad(&src, harness::toml_error(&text, &e)))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let frac = |v: Option<f64>, key: &str, default: f64| match v {
            None => Ok(default),
            Some(x) if x.is_finite() && x > 0.0 && x < 1.0 => Ok(x),
            Some(x) => Err(bad(
                &src,
                format!("{key} = {x}: allowed above 0 and below 1"),
            )),
        };
        let tolerance = frac(f.tolerance, "tolerance", DEFAULT_TOLERANCE)?;
        let similar = frac(f.similar, "similar", DEFAULT_SIMILAR)?;
        let mut studies = BTreeMap::new();
        for (name, s) in &f.studies {
            let sweep = match (&s.sweep, &s.scenario) {
                (Some(p), None) => Sweep::from_file(&dir.join(p))?,
                (None, Some(p)) => Sweep::single(&dir.join(p))?,
                _ => {
                    return Err(bad(
                        &src,
                        format!(
                            "studies.{name}: give either sweep = \"FILE\" or scenario = \"FILE\""
                        ),
                    ));
                }
            };
            let sweep = match &s.set {
                Some(set) => {
                    let sets: Vec<(String, toml::Value)> =
                        set.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
                    sweep.with_case_sets(&format!("studies.{name}.set"), &|_, _| sets.clone())?
                }
                None => sweep,
            };
            if !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(bad(
                    &src,
                    format!("studies.{name}: a study name is letters, digits, _ and -"),
                ));
            }
            studies.insert(name.clone(), sweep);
        }
        if f.variant.is_empty() {
            return Err(bad(
                &src,
                "give at least one [[variant]] (the first is the baseline)",
            ));
        }
        let mut variants: Vec<Variant> = Vec::new();
        for (i, v) in f.variant.iter().enumerate() {
            let at = format!("variant[{i}] ({})", v.id);
            if v.id.is_empty()
                || !v
                    .id
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(bad(&src, format!("{at}: id is letters, digits, _ and -")));
            }
            if variants.iter().any(|w| w.id == v.id) {
                return Err(bad(&src, format!("{at}: a second variant with this id")));
            }
            for (key, x) in [
                ("dt_scale", v.dt_scale),
                ("stiffness_scale", v.stiffness_scale),
            ] {
                if let Some(x) = x
                    && !(x.is_finite() && (0.01..=100.0).contains(&x))
                {
                    return Err(bad(&src, format!("{at}: {key} = {x}: allowed 0.01 to 100")));
                }
            }
            let set = v
                .set
                .iter()
                .flatten()
                .map(|(k, val)| (k.clone(), val.clone()))
                .collect();
            variants.push(Variant {
                id: v.id.clone(),
                label: v.label.clone(),
                dt_scale: v.dt_scale,
                stiffness_scale: v.stiffness_scale,
                set,
            });
        }
        let mut claims = Vec::new();
        for (i, c) in f.claim.iter().enumerate() {
            claims.push(check_claim(&src, i, c, &studies)?);
        }
        if claims.is_empty() {
            return Err(bad(&src, "give at least one [[claim]]"));
        }
        // Every variant applied to every study here, so that a bad variant fails before any
        // case runs.
        for v in &variants {
            for s in studies.values() {
                apply(s, v)?;
            }
        }
        Ok(Claims {
            name: f.name.unwrap_or_else(|| "claims".into()),
            description: f.description.unwrap_or_default(),
            source_name: src,
            tolerance,
            similar,
            studies,
            variants,
            claims,
        })
    }
}

fn check_claim(
    src: &str,
    i: usize,
    c: &ClaimFile,
    studies: &BTreeMap<String, Sweep>,
) -> Result<Claim, HarnessError> {
    let at = format!("claim[{i}] ({})", c.id);
    let case_ref = |s: &str| -> Result<CaseRef, HarnessError> {
        let (study, id) = s.split_once(':').ok_or_else(|| {
            bad(
                src,
                format!("{at}: case \"{s}\": give STUDY:CASE, e.g. fig7:c0001"),
            )
        })?;
        let sw = studies.get(study).ok_or_else(|| {
            bad(
                src,
                format!("{at}: case \"{s}\": no study \"{study}\" in [studies]"),
            )
        })?;
        if !sw.cases.iter().any(|k| k.id == id) {
            return Err(bad(
                src,
                format!(
                    "{at}: case \"{s}\": study {study} has cases {}",
                    sw.cases
                        .iter()
                        .map(|k| k.id.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
        Ok(CaseRef {
            study: study.into(),
            id: id.into(),
        })
    };
    let quantities = c
        .quantities
        .iter()
        .flatten()
        .map(|q| {
            Quantity::parse(q).ok_or_else(|| {
                bad(
                    src,
                    format!(
                        "{at}: quantity \"{q}\": one of torque, speed, power, {}",
                        SCALARS.map(|(n, _)| n).join(", ")
                    ),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut joints: Vec<String> = match &c.joints {
        Some(j) => j.clone(),
        None => JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
    };
    for j in &joints {
        if !JOINT_NAMES.contains(&j.as_str()) {
            return Err(bad(
                src,
                format!("{at}: joint \"{j}\": one of {}", JOINT_NAMES.join(", ")),
            ));
        }
    }
    let kind = match c.kind.as_str() {
        "more" => Kind::More,
        "count_more" => Kind::CountMore(
            c.at_least
                .ok_or_else(|| bad(src, format!("{at}: kind = \"count_more\" needs at_least")))?,
        ),
        "similar" => Kind::Similar,
        "above" | "below" => {
            let t = c
                .threshold
                .ok_or_else(|| bad(src, format!("{at}: kind = \"{}\" needs threshold", c.kind)))?;
            if !t.is_finite() {
                return Err(bad(src, format!("{at}: threshold = {t}: a finite number")));
            }
            if c.kind == "above" {
                Kind::Above(t)
            } else {
                Kind::Below(t)
            }
        }
        "not_compared" => Kind::NotCompared(
            c.why
                .clone()
                .ok_or_else(|| bad(src, format!("{at}: kind = \"not_compared\" needs why")))?,
        ),
        k => {
            return Err(bad(
                src,
                format!(
                    "{at}: kind = \"{k}\": one of more, count_more, similar, above, below, not_compared"
                ),
            ));
        }
    };
    let compared = !matches!(kind, Kind::NotCompared(_));
    if compared && quantities.is_empty() {
        return Err(bad(src, format!("{at}: give quantities")));
    }
    let case = c.case.as_deref().map(case_ref).transpose()?;
    if compared && case.is_none() {
        return Err(bad(src, format!("{at}: give case = \"STUDY:CASE\"")));
    }
    let than = c
        .than
        .iter()
        .flatten()
        .map(|s| case_ref(s))
        .collect::<Result<Vec<_>, _>>()?;
    let needs_than = matches!(kind, Kind::More | Kind::CountMore(_) | Kind::Similar);
    if needs_than && than.is_empty() {
        return Err(bad(src, format!("{at}: give than = [\"STUDY:CASE\", …]")));
    }
    if let Kind::CountMore(n) = kind
        && (n == 0 || n > joints.len())
    {
        return Err(bad(
            src,
            format!(
                "{at}: at_least = {n}: allowed 1 to {} (the joints compared)",
                joints.len()
            ),
        ));
    }
    if matches!(kind, Kind::Above(_) | Kind::Below(_))
        && quantities.iter().any(|q| !matches!(q, Quantity::Scalar(_)))
    {
        return Err(bad(
            src,
            format!("{at}: kind = \"{}\" takes scalar quantities", c.kind),
        ));
    }
    if let Some(t) = c.abs_tol
        && !(t.is_finite() && t >= 0.0)
    {
        return Err(bad(src, format!("{at}: abs_tol = {t}: allowed 0 or above")));
    }
    if quantities.iter().all(|q| matches!(q, Quantity::Scalar(_))) && c.joints.is_none() {
        joints.clear();
    }
    Ok(Claim {
        id: c.id.clone(),
        figure: c.figure.clone(),
        paper: c.paper.clone(),
        kind,
        quantities,
        joints,
        case,
        than,
        abs_tol: c.abs_tol,
        note: c.note.clone(),
    })
}

/// `sweep` with variant `v` applied to every case.
fn apply(sweep: &Sweep, v: &Variant) -> Result<Sweep, HarnessError> {
    sweep.with_case_sets(&format!("variant {}", v.id), &|_, r| {
        let mut sets = v.set.clone();
        if let Some(k) = v.dt_scale {
            sets.push(("sim.dt".into(), toml::Value::Float(r.sim.dt * k)));
        }
        if let Some(k) = v.stiffness_scale {
            match r.sim.contact.sole {
                sim::Sole::Spheres => {
                    sets.push((
                        "contact.e_m".into(),
                        toml::Value::Float(r.sim.contact.e_m * k),
                    ));
                }
                sim::Sole::Layer(l) => sets.push((
                    "contact.layer_modulus".into(),
                    toml::Value::Float(l.modulus * k),
                )),
            }
        }
        sets
    })
}

/// One verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "verdict", content = "why", rename_all = "snake_case")]
pub enum Verdict {
    /// The claimed direction, beyond the tolerance, everywhere the claim says.
    Agrees,
    /// The opposite somewhere, beyond the tolerance (or fewer joints than claimed).
    Disagrees,
    /// No difference beyond the tolerance where the claim states one.
    WithinTolerance,
    /// A case the claim compares fell (which, when).
    Fell(String),
    /// The metric has no figure for this quantity.
    NotApplicable,
    /// Not compared (why).
    NotCompared(String),
}

impl Verdict {
    fn cell(&self) -> String {
        match self {
            Verdict::Agrees => "agrees".into(),
            Verdict::Disagrees => "**disagrees**".into(),
            Verdict::WithinTolerance => "within tol.".into(),
            Verdict::Fell(_) => "fell".into(),
            Verdict::NotApplicable => "—".into(),
            Verdict::NotCompared(_) => "not compared".into(),
        }
    }
}

/// A claim evaluated under one variant and metric: the verdict and the numbers behind it.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// The claim's id.
    pub claim: String,
    /// The variant's id.
    pub variant: String,
    /// The metric.
    pub metric: Metric,
    /// The verdict.
    #[serde(flatten)]
    pub verdict: Verdict,
    /// The comparison in numbers, e.g. `l_knee 178.3 vs 159.3 N m (+10.7 %)`.
    pub detail: String,
}

/// The figure of `q` for `joint` (or the run) in summary `s` by `metric`; `plan` holds the
/// figures of the case's plan.
fn figure(
    s: &Summary,
    plan: &PlanFigures,
    q: Quantity,
    joint: &str,
    metric: Metric,
) -> Option<f64> {
    let js = s.joints.get(joint);
    let d = s
        .sizing
        .as_ref()
        .and_then(|z| z.joints.get(joint))
        .map(|z| &z.demand);
    match q {
        Quantity::Torque => match metric {
            Metric::Steady => js.map(|j| j.peak_torque_window_steady_nm),
            Metric::Whole => js.map(|j| j.peak_torque_window_nm),
            Metric::Raw => js.map(|j| j.peak_torque_nm),
            Metric::Rms => d.map(|d| d.rms_torque.steady_nm),
        },
        Quantity::Speed => match metric {
            Metric::Steady => js.map(|j| j.peak_speed_window_steady_rad_s),
            Metric::Whole => js.map(|j| j.peak_speed_window_rad_s),
            Metric::Raw => js.map(|j| j.peak_speed_rad_s),
            Metric::Rms => None,
        },
        Quantity::Power => d.map(|d| match metric {
            Metric::Steady => d.power.motoring_peak_window_steady_w.value,
            Metric::Whole => d.power.motoring_peak_window_w.value,
            Metric::Raw => d.power.motoring_peak_w.value,
            Metric::Rms => d.power.motoring_mean_w,
        }),
        Quantity::Scalar(k) => {
            if metric != Metric::Steady {
                return None;
            }
            match k {
                Scalar::MarginPlanned => Some(s.min_margin_planned_m),
                Scalar::MarginMeasured => s.min_margin_measured_m,
                Scalar::ZmpRms => s.zmp_rms_error_m,
                Scalar::WorkPerStep => s.sizing.as_ref().map(|z| z.positive_work_per_step_j),
                Scalar::HipHeight => Some(plan.hip_height_max_m),
                Scalar::KneeBend => Some(plan.knee_bend_max_rad),
                Scalar::FootAngleError => s
                    .touchdowns
                    .iter()
                    .map(|t| (t.foot_angle_rad - t.planned_foot_angle_rad).abs())
                    .chain(
                        s.liftoffs
                            .iter()
                            .map(|l| (l.foot_angle_rad - l.planned_foot_angle_rad).abs()),
                    )
                    .reduce(f64::max),
                Scalar::NotHeelFirst => Some(
                    s.touchdowns
                        .iter()
                        .filter(|t| t.first_point != "heel")
                        .count() as f64,
                ),
                Scalar::NotToeLast => {
                    Some(s.liftoffs.iter().filter(|l| l.last_point != "toe").count() as f64)
                }
            }
        }
    }
}

/// What a claim reads of a case's plan (the same under every variant: the planner sees no
/// simulator setting).
#[derive(Debug, Clone, Copy)]
struct PlanFigures {
    /// H_hmax, the hip height of the plan (eq. 7; `gait.hip_height = "auto"` picks it), m.
    hip_height_max_m: f64,
    /// The largest planned knee flexion |q| of either knee over the steady steps (1 kHz), rad.
    knee_bend_max_rad: f64,
}

impl PlanFigures {
    fn of(p: &planner::WalkingPattern) -> PlanFigures {
        let (t0, t1) = p.steady_interval();
        let knees = ["l_knee", "r_knee"].map(|n| {
            JOINT_NAMES
                .iter()
                .position(|j| *j == n)
                .expect("the 12 joints include both knees")
        });
        let knee_bend_max_rad = p
            .iter_1khz()
            .filter(|s| s.t >= t0 && s.t <= t1)
            .flat_map(|s| knees.map(|k| s.q[k].abs()))
            .fold(0.0, f64::max);
        PlanFigures {
            hip_height_max_m: p.hip_heights().0,
            knee_bend_max_rad,
        }
    }
}

/// What a comparison reads of one case.
struct CaseData {
    summary: Summary,
    plan: PlanFigures,
}

/// Signed relative difference of a over b, by the larger magnitude.
fn rel(a: f64, b: f64) -> f64 {
    let m = a.abs().max(b.abs());
    if m == 0.0 { 0.0 } else { (a - b) / m }
}

/// A case's figure of a quantity for a joint ("" for a scalar) by the metric evaluated.
type Lookup<'a> = dyn Fn(&CaseRef, Quantity, &str) -> Option<f64> + 'a;

/// Claim `c` evaluated on the figures `get` gives; `fell_at` gives the instant a case fell.
fn evaluate(
    c: &Claim,
    get: &Lookup<'_>,
    fell_at: &dyn Fn(&CaseRef) -> Option<f64>,
    tol: f64,
    similar: f64,
) -> (Verdict, String) {
    if let Kind::NotCompared(why) = &c.kind {
        return (Verdict::NotCompared(why.clone()), why.clone());
    }
    let case = c
        .case
        .as_ref()
        .expect("checked: a compared claim has a case");
    let fell: Vec<String> = std::iter::once(case)
        .chain(&c.than)
        .filter_map(|r| fell_at(r).map(|t| format!("{} at {t:.2} s", r.text())))
        .collect();
    if !fell.is_empty() {
        let w = fell.join(", ");
        return (Verdict::Fell(w.clone()), format!("fell: {w}"));
    }
    // Each compared pair: (what, a, b, unit, difference); a difference is relative unless the
    // claim gives an absolute tolerance.
    let mut pairs: Vec<(String, f64, f64, Quantity)> = Vec::new();
    let targets: Vec<Option<&str>> = if c.joints.is_empty() {
        vec![None]
    } else {
        c.joints.iter().map(|j| Some(j.as_str())).collect()
    };
    for &q in &c.quantities {
        for j in &targets {
            let jn = j.unwrap_or("");
            let Some(a) = get(case, q, jn) else {
                continue;
            };
            let others: Vec<&CaseRef> = match c.kind {
                Kind::Above(_) | Kind::Below(_) => Vec::new(),
                _ => c.than.iter().collect(),
            };
            if matches!(c.kind, Kind::Above(_) | Kind::Below(_)) {
                pairs.push((j.unwrap_or(scalar_name(q)).to_string(), a, 0.0, q));
            }
            for o in others {
                let Some(b) = get(o, q, jn) else {
                    continue;
                };
                let what = match j {
                    Some(j) if c.quantities.len() > 1 => format!("{j} {}", quantity_name(q)),
                    Some(j) => j.to_string(),
                    None => scalar_name(q).to_string(),
                };
                let what = if c.than.len() > 1 {
                    format!("{what} vs {}", o.text())
                } else {
                    what
                };
                pairs.push((what, a, b, q));
            }
        }
    }
    if pairs.is_empty() {
        return (Verdict::NotApplicable, String::new());
    }
    // +1 claimed direction beyond tolerance, −1 opposite, 0 within.
    let sign = |a: f64, b: f64| -> i32 {
        let (d, t) = match c.abs_tol {
            Some(t) => (a - b, t),
            None => (rel(a, b), tol),
        };
        if d > t {
            1
        } else if d < -t {
            -1
        } else {
            0
        }
    };
    let detail = |(what, a, b, q): &(String, f64, f64, Quantity)| {
        let (sa, sb) = (q.shown(*a), q.shown(*b));
        let digits = match q {
            Quantity::Speed => 2,
            Quantity::Scalar(Scalar::KneeBend | Scalar::FootAngleError) => 3,
            Quantity::Scalar(Scalar::NotHeelFirst | Scalar::NotToeLast) => 0,
            _ => 1,
        };
        let unit = match q.unit() {
            "" => String::new(),
            u => format!(" {u}"),
        };
        match c.kind {
            Kind::Above(t) | Kind::Below(t) => format!(
                "{what} {sa:.digits$}{unit} ({} {:.digits$})",
                if matches!(c.kind, Kind::Above(_)) {
                    "above"
                } else {
                    "at most"
                },
                q.shown(t)
            ),
            _ => format!(
                "{what} {sa:.digits$} vs {sb:.digits$}{unit} ({:+.1} %)",
                100.0 * rel(*a, *b)
            ),
        }
    };
    let text = pairs.iter().map(detail).collect::<Vec<_>>().join("; ");
    let signs: Vec<i32> = pairs.iter().map(|p| sign(p.1, p.2)).collect();
    let verdict = match c.kind {
        Kind::Above(t) | Kind::Below(t) => {
            let ok = |v: f64| {
                if matches!(c.kind, Kind::Above(_)) {
                    v > t
                } else {
                    v <= t
                }
            };
            if pairs.iter().all(|p| ok(p.1)) {
                Verdict::Agrees
            } else {
                Verdict::Disagrees
            }
        }
        Kind::More => {
            if signs.iter().all(|&s| s == 1) {
                Verdict::Agrees
            } else if signs.contains(&-1) {
                Verdict::Disagrees
            } else {
                Verdict::WithinTolerance
            }
        }
        Kind::CountMore(n) => {
            let more = signs.iter().filter(|&&s| s == 1).count();
            let less = signs.iter().filter(|&&s| s == -1).count();
            let verdict = if more >= n {
                Verdict::Agrees
            } else {
                Verdict::Disagrees
            };
            return (
                verdict,
                format!(
                    "{more} of {} more, {less} less, {} within (claimed at least {n} more): {text}",
                    signs.len(),
                    signs.len() - more - less
                ),
            );
        }
        Kind::Similar => {
            let off: Vec<&(String, f64, f64, Quantity)> = pairs
                .iter()
                .filter(|(_, a, b, _)| rel(*a, *b).abs() > similar)
                .collect();
            let verdict = if off.is_empty() {
                Verdict::Agrees
            } else {
                Verdict::Disagrees
            };
            let worst = pairs
                .iter()
                .max_by(|x, y| rel(x.1, x.2).abs().total_cmp(&rel(y.1, y.2).abs()))
                .map(detail)
                .unwrap_or_default();
            return (
                verdict,
                format!(
                    "{} of {} within {:.0} %; largest difference {worst}{}",
                    pairs.len() - off.len(),
                    pairs.len(),
                    100.0 * similar,
                    if off.is_empty() {
                        String::new()
                    } else {
                        format!(
                            "; outside: {}",
                            off.iter()
                                .map(|p| p.0.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    }
                ),
            );
        }
        Kind::NotCompared(_) => unreachable!("returned above"),
    };
    (verdict, text)
}

fn quantity_name(q: Quantity) -> &'static str {
    match q {
        Quantity::Torque => "torque",
        Quantity::Speed => "speed",
        Quantity::Power => "power",
        Quantity::Scalar(_) => scalar_name(q),
    }
}

fn scalar_name(q: Quantity) -> &'static str {
    match q {
        Quantity::Scalar(k) => SCALARS
            .iter()
            .find(|(_, s)| *s == k)
            .map(|(n, _)| *n)
            .unwrap_or(""),
        _ => "",
    }
}

/// Options of a comparison.
pub struct ClaimsOptions<'a> {
    /// Worker threads per study.
    pub jobs: usize,
    /// Called with a line as each study of each variant completes.
    pub progress: Option<&'a (dyn Fn(&str) + Sync)>,
    /// Ctrl-C: no new case starts, the running ones stop (the cases done are kept and a rerun
    /// resumes).
    pub stop: Option<&'a std::sync::atomic::AtomicBool>,
}

impl std::fmt::Debug for ClaimsOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClaimsOptions")
            .field("jobs", &self.jobs)
            .finish_non_exhaustive()
    }
}

/// The comparison's result.
#[derive(Debug, Clone, Serialize)]
pub struct ClaimsReport {
    /// Every evaluation: each claim on every metric for the baseline, on the headline metric
    /// for every other variant.
    pub evaluations: Vec<Evaluation>,
}

/// Runs every study under every variant into `out/runs/` (cases already complete there are
/// kept), evaluates the claims and writes `claims.md`, `claims.csv` and `claims.json`.
pub fn run_claims(
    claims: &Claims,
    out: &Path,
    opts: &ClaimsOptions<'_>,
) -> Result<ClaimsReport, HarnessError> {
    harness::check_folder(out)?;
    let mut data: BTreeMap<String, BTreeMap<CaseRef, CaseData>> = BTreeMap::new();
    // The plan's figures are the same under every variant: planned once.
    let mut plans: BTreeMap<CaseRef, PlanFigures> = BTreeMap::new();
    for (name, sweep) in &claims.studies {
        for c in &sweep.cases {
            let mut sc = harness::LoadedScenario::from_str(&c.scenario_text, &sweep.source_name)?;
            sc.base_dir = sweep.base_dir.clone();
            let p = harness::plan(&sc, &harness::resolve(&sc)?)?;
            plans.insert(
                CaseRef {
                    study: name.clone(),
                    id: c.id.clone(),
                },
                PlanFigures::of(&p),
            );
        }
    }
    for v in &claims.variants {
        let mut per = BTreeMap::new();
        for (name, sweep) in &claims.studies {
            let sw = apply(sweep, v)?;
            let dir = out.join("runs").join(&v.id).join(name);
            std::fs::create_dir_all(&dir).map_err(|e| {
                HarnessError::input(format!("{}: cannot create: {e}", dir.display()))
            })?;
            run_sweep(
                &sw,
                &dir,
                &SweepOptions {
                    jobs: opts.jobs,
                    shard: None,
                    progress: None,
                    stop: opts.stop,
                },
            )?;
            for c in &sw.cases {
                let path = dir.join("cases").join(&c.id).join("summary.json");
                let text = harness::read_text(&path, "case summary")?;
                let summary: Summary = serde_json::from_str(&text)
                    .map_err(|e| HarnessError::input(format!("{}: {e}", path.display())))?;
                let r = CaseRef {
                    study: name.clone(),
                    id: c.id.clone(),
                };
                let plan = plans[&r];
                per.insert(r, CaseData { summary, plan });
            }
            if let Some(p) = opts.progress {
                p(&format!(
                    "{}: {name} ({} cases) done",
                    v.label,
                    sw.cases.len()
                ));
            }
        }
        data.insert(v.id.clone(), per);
    }
    let mut evaluations = Vec::new();
    for (vi, v) in claims.variants.iter().enumerate() {
        let metrics: &[Metric] = if vi == 0 {
            &Metric::ALL
        } else {
            &[Metric::Steady]
        };
        let cases = &data[&v.id];
        let fell_at = |r: &CaseRef| {
            let s = &cases[r].summary;
            s.fell.then(|| s.fall_time_s.unwrap_or(s.duration_s))
        };
        for c in &claims.claims {
            for &m in metrics {
                let get = |r: &CaseRef, q: Quantity, j: &str| {
                    let d = &cases[r];
                    figure(&d.summary, &d.plan, q, j, m)
                };
                let (verdict, detail) =
                    evaluate(c, &get, &fell_at, claims.tolerance, claims.similar);
                evaluations.push(Evaluation {
                    claim: c.id.clone(),
                    variant: v.id.clone(),
                    metric: m,
                    verdict,
                    detail,
                });
            }
        }
    }
    let report = ClaimsReport { evaluations };
    let md = markdown(claims, &report);
    harness::write_atomic(&out.join("claims.md"), md.as_bytes())?;
    harness::write_atomic(&out.join("claims.csv"), csv(&report).as_bytes())?;
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| HarnessError::input(format!("claims.json: {e}")))?;
    harness::write_atomic(&out.join("claims.json"), (json + "\n").as_bytes())?;
    Ok(report)
}

fn csv(r: &ClaimsReport) -> String {
    let mut s = String::from("claim,variant,metric,verdict,detail\n");
    for e in &r.evaluations {
        let m = serde_json::to_value(e.metric)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let v = match &e.verdict {
            Verdict::Agrees => "agrees",
            Verdict::Disagrees => "disagrees",
            Verdict::WithinTolerance => "within_tolerance",
            Verdict::Fell(_) => "fell",
            Verdict::NotApplicable => "not_applicable",
            Verdict::NotCompared(_) => "not_compared",
        };
        let _ = writeln!(
            s,
            "{},{},{m},{v},\"{}\"",
            e.claim,
            e.variant,
            e.detail.replace('"', "\"\"")
        );
    }
    s
}

fn find<'a>(r: &'a ClaimsReport, claim: &str, variant: &str, m: Metric) -> Option<&'a Evaluation> {
    r.evaluations
        .iter()
        .find(|e| e.claim == claim && e.variant == variant && e.metric == m)
}

/// The claims table and each claim's numbers, as Markdown.
pub fn markdown(claims: &Claims, r: &ClaimsReport) -> String {
    let base = &claims.variants[0];
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", claims.name);
    if !claims.description.is_empty() {
        let _ = writeln!(s, "{}\n", claims.description);
    }
    let _ = writeln!(
        s,
        "From `{}`. A difference counts when it exceeds {:.0} % of the larger figure (or the claim's \
         stated absolute tolerance); \"almost similar\" is within {:.0} %. Metrics, fixed before \
         comparing: **steady windowed peak** (the headline: the peak of the moving-window mean, \
         `output.peak_window_s`, 10 ms unless a variant changes it, over the plan's steady steps), \
         whole-run windowed peak, whole-run raw peak (every simulator step), and over the steady \
         steps the RMS torque or the mean motoring power; a figure of the whole run or of the plan \
         (a margin, the work per step, a planned height or bend) is one number, shown under the \
         headline. Baseline: {}; the columns after the metrics give the headline verdict under \
         each variant.\n",
        claims.source_name,
        100.0 * claims.tolerance,
        100.0 * claims.similar,
        base.label
    );
    let mut head = String::from("| claim | figure | the paper says |");
    let mut rule = String::from("|---|---|---|");
    for m in Metric::ALL {
        let _ = write!(head, " {} |", m.label());
        rule.push_str("---|");
    }
    for v in &claims.variants[1..] {
        let _ = write!(head, " {} |", v.label);
        rule.push_str("---|");
    }
    let _ = writeln!(s, "{head}\n{rule}");
    let mut tally: BTreeMap<&str, usize> = BTreeMap::new();
    for c in &claims.claims {
        let mut row = format!("| {} | {} | {} |", c.id, c.figure, c.paper);
        for m in Metric::ALL {
            let e = find(r, &c.id, &base.id, m);
            let cell = e.map(|e| e.verdict.cell()).unwrap_or_default();
            if m == Metric::Steady
                && let Some(e) = e
            {
                *tally.entry(verdict_key(&e.verdict)).or_default() += 1;
            }
            let _ = write!(row, " {cell} |");
        }
        for v in &claims.variants[1..] {
            let cell = find(r, &c.id, &v.id, Metric::Steady)
                .map(|e| e.verdict.cell())
                .unwrap_or_default();
            let _ = write!(row, " {cell} |");
        }
        let _ = writeln!(s, "{row}");
    }
    let _ = writeln!(
        s,
        "\nOn the headline metric at the baseline: {}.\n",
        tally
            .iter()
            .map(|(k, n)| format!("{n} {k}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(s, "## The numbers\n");
    for c in &claims.claims {
        let _ = writeln!(s, "### {} ({})\n", c.id, c.figure);
        let _ = writeln!(s, "The paper: {}.", c.paper);
        if let Some(case) = &c.case {
            let than = c.than.iter().map(CaseRef::text).collect::<Vec<_>>();
            let _ = writeln!(
                s,
                "Compared: {}{}.",
                case.text(),
                if than.is_empty() {
                    String::new()
                } else {
                    format!(" against {}", than.join(", "))
                }
            );
        }
        if let Some(n) = &c.note {
            let _ = writeln!(s, "{n}");
        }
        let _ = writeln!(s);
        if let Kind::NotCompared(why) = &c.kind {
            let _ = writeln!(s, "Not compared: {why}\n");
            continue;
        }
        for m in Metric::ALL {
            if let Some(e) = find(r, &c.id, &base.id, m)
                && e.verdict != Verdict::NotApplicable
            {
                let _ = writeln!(
                    s,
                    "- {}, {}: {} — {}",
                    base.label,
                    m.label(),
                    e.verdict.cell(),
                    e.detail
                );
            }
        }
        for v in &claims.variants[1..] {
            if let Some(e) = find(r, &c.id, &v.id, Metric::Steady) {
                let _ = writeln!(
                    s,
                    "- {}, {}: {} — {}",
                    v.label,
                    Metric::Steady.label(),
                    e.verdict.cell(),
                    e.detail
                );
            }
        }
        let _ = writeln!(s);
    }
    s
}

fn verdict_key(v: &Verdict) -> &'static str {
    match v {
        Verdict::Agrees => "agree",
        Verdict::Disagrees => "disagree",
        Verdict::WithinTolerance => "within tolerance",
        Verdict::Fell(_) => "fell",
        Verdict::NotApplicable => "not applicable",
        Verdict::NotCompared(_) => "not compared",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(study: &str, id: &str) -> CaseRef {
        CaseRef {
            study: study.into(),
            id: id.into(),
        }
    }

    fn claim(kind: Kind, q: Quantity, joints: &[&str], than: usize) -> Claim {
        Claim {
            id: "x".into(),
            figure: "Fig. 0".into(),
            paper: "p".into(),
            kind,
            quantities: vec![q],
            joints: joints.iter().map(|j| j.to_string()).collect(),
            case: Some(r("s", "a")),
            than: (0..than).map(|k| r("s", &format!("b{k}"))).collect(),
            abs_tol: None,
            note: None,
        }
    }

    /// Figures by (case id, joint): the claimed case "a", the others "b0", "b1".
    fn table(
        rows: &'static [(&'static str, &'static str, f64)],
    ) -> impl Fn(&CaseRef, Quantity, &str) -> Option<f64> {
        move |c: &CaseRef, _q: Quantity, j: &str| {
            rows.iter()
                .find(|(id, joint, _)| *id == c.id && *joint == j)
                .map(|r| r.2)
        }
    }

    const STOOD: fn(&CaseRef) -> Option<f64> = |_| None;

    #[test]
    fn more_needs_the_direction_beyond_the_tolerance_on_every_joint_and_case() {
        let c = claim(Kind::More, Quantity::Torque, &["l_knee", "r_knee"], 1);
        // 110 against 100: +9.1 % of the larger, above 4 %.
        let agree = table(&[
            ("a", "l_knee", 110.0),
            ("b0", "l_knee", 100.0),
            ("a", "r_knee", 120.0),
            ("b0", "r_knee", 100.0),
        ]);
        let (v, d) = evaluate(&c, &agree, &STOOD, 0.04, 0.1);
        assert_eq!(v, Verdict::Agrees, "{d}");
        assert!(d.contains("l_knee 110.0 vs 100.0 N m (+9.1 %)"), "{d}");
        // One joint at +2.9 %: not shown.
        let within = table(&[
            ("a", "l_knee", 110.0),
            ("b0", "l_knee", 100.0),
            ("a", "r_knee", 103.0),
            ("b0", "r_knee", 100.0),
        ]);
        assert_eq!(
            evaluate(&c, &within, &STOOD, 0.04, 0.1).0,
            Verdict::WithinTolerance
        );
        // One joint at -5 %: the opposite.
        let opposite = table(&[
            ("a", "l_knee", 110.0),
            ("b0", "l_knee", 100.0),
            ("a", "r_knee", 95.0),
            ("b0", "r_knee", 100.0),
        ]);
        assert_eq!(
            evaluate(&c, &opposite, &STOOD, 0.04, 0.1).0,
            Verdict::Disagrees
        );
        // Against two cases: the larger of them must be exceeded too.
        let c2 = claim(Kind::More, Quantity::Torque, &["l_knee"], 2);
        let two = table(&[
            ("a", "l_knee", 110.0),
            ("b0", "l_knee", 100.0),
            ("b1", "l_knee", 108.0),
        ]);
        assert_eq!(
            evaluate(&c2, &two, &STOOD, 0.04, 0.1).0,
            Verdict::WithinTolerance
        );
    }

    #[test]
    fn count_more_counts_the_joints_beyond_the_tolerance() {
        let c = claim(
            Kind::CountMore(2),
            Quantity::Speed,
            &["l_knee", "r_knee", "l_hip_yaw"],
            1,
        );
        let f = table(&[
            ("a", "l_knee", 5.0),
            ("b0", "l_knee", 4.0), // +20 %
            ("a", "r_knee", 4.0),
            ("b0", "r_knee", 4.0), // 0
            ("a", "l_hip_yaw", 0.9),
            ("b0", "l_hip_yaw", 1.0), // -10 %
        ]);
        let (v, d) = evaluate(&c, &f, &STOOD, 0.04, 0.1);
        assert_eq!(v, Verdict::Disagrees);
        assert!(
            d.starts_with("1 of 3 more, 1 less, 1 within (claimed at least 2 more)"),
            "{d}"
        );
        let c1 = claim(
            Kind::CountMore(1),
            Quantity::Speed,
            &["l_knee", "r_knee", "l_hip_yaw"],
            1,
        );
        assert_eq!(evaluate(&c1, &f, &STOOD, 0.04, 0.1).0, Verdict::Agrees);
    }

    #[test]
    fn similar_is_every_figure_within_its_tolerance() {
        let c = claim(Kind::Similar, Quantity::Torque, &["l_knee", "r_knee"], 1);
        // +4.8 % and -11 % (of the larger, 100): the second is outside 10 %.
        let f = table(&[
            ("a", "l_knee", 105.0),
            ("b0", "l_knee", 100.0),
            ("a", "r_knee", 89.0),
            ("b0", "r_knee", 100.0),
        ]);
        let (v, d) = evaluate(&c, &f, &STOOD, 0.04, 0.1);
        assert_eq!(v, Verdict::Disagrees);
        assert!(
            d.contains("1 of 2 within 10 %") && d.ends_with("outside: r_knee"),
            "{d}"
        );
        assert_eq!(evaluate(&c, &f, &STOOD, 0.04, 0.12).0, Verdict::Agrees);
    }

    #[test]
    fn above_and_below_are_against_the_threshold_and_a_fall_decides_nothing() {
        let c = claim(
            Kind::Above(0.010),
            Quantity::Scalar(Scalar::MarginPlanned),
            &[],
            0,
        );
        let f = |v: f64| move |_: &CaseRef, _: Quantity, _: &str| Some(v);
        let (v, d) = evaluate(&c, &f(0.012), &STOOD, 0.04, 0.1);
        assert_eq!(v, Verdict::Agrees);
        assert_eq!(d, "min_margin_planned_m 12.0 mm (above 10.0)");
        assert_eq!(
            evaluate(&c, &f(0.008), &STOOD, 0.04, 0.1).0,
            Verdict::Disagrees
        );
        assert_eq!(
            evaluate(&c, &f(-0.005), &STOOD, 0.04, 0.1).0,
            Verdict::Disagrees
        );
        let fell = |x: &CaseRef| (x.id == "a").then_some(3.25);
        let (v, d) = evaluate(&c, &f(0.012), &fell, 0.04, 0.1);
        assert_eq!(v, Verdict::Fell("s:a at 3.25 s".into()));
        assert_eq!(d, "fell: s:a at 3.25 s");
        let b = claim(
            Kind::Below(0.0),
            Quantity::Scalar(Scalar::NotHeelFirst),
            &[],
            0,
        );
        assert_eq!(evaluate(&b, &f(0.0), &STOOD, 0.04, 0.1).0, Verdict::Agrees);
        assert_eq!(
            evaluate(&b, &f(1.0), &STOOD, 0.04, 0.1).0,
            Verdict::Disagrees
        );
        // A metric without a figure for the quantity.
        let none = |_: &CaseRef, _: Quantity, _: &str| None;
        assert_eq!(
            evaluate(&c, &none, &STOOD, 0.04, 0.1).0,
            Verdict::NotApplicable
        );
    }
}
