//! The walking controller: turns the planned [`PatternSample`] and the measured [`SimState`]
//! into the joint servo's targets each control tick.
//!
//! Method (see `docs/control.md`): the planned pattern is tracked by the stiff joint servo,
//! and a stabiliser corrects the trunk target before the leg IK:
//! - divergent component of motion (DCM) feedback gives a desired ZMP
//!   `p_d = p_ref + k_dcm·(ξ − ξ_ref)`, `ξ = c + ċ/ω`, `ω = √(g / z_c)`, clamped into the
//!   planned support polygon;
//! - ZMP tracking moves the commanded trunk position horizontally,
//!   `Δ̇ = k_zmp·(p − p_d) − k_com·(ξ − ξ_ref) − Δ / T_leak` (Kajita et al. 2010, "Biped walking stabilization
//!   based on linear inverted pendulum tracking"), `p` the measured ZMP;
//! - trunk attitude feedback tilts the commanded trunk against the measured roll and pitch
//!   error;
//! - swing-foot placement: the swing foot's target is shifted so that it lands at its planned
//!   place relative to the measured stance foot, not relative to the (slightly tilted) trunk,
//!   and raised by how far the measured stance foot has sunk and tilted (landing height), so
//!   that the heel meets the ground when planned; a clearance guard lifts it over ground steps;
//!
//! - quasi-static feed-forward torques: each leg joint holds the weight of its distal links
//!   against the planned ground reaction on its foot.
//!
//! The joint targets are the analytic leg IK of the corrected trunk pose to the (shifted)
//! planned foot poses. No allocation per tick.

use model::polygon::clamp_into;
use model::{NUM_JOINTS, RobotModel, Side, Terrain};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};
use planner::{Contact, PatternSample};
use sim::SimState;

/// Low-pass time constant of the planned CoM acceleration, s.
const ACC_TIME: f64 = 0.02;

/// Height difference within a sphere's reach that the clearance guard treats as a ground
/// step, m.
const EDGE_STEP: f64 = 0.002;

/// Fastest rise of the clearance guard's lift, m/s.
const LIFT_RATE: f64 = 0.5;

/// Decay time of the clearance guard's lift, s.
const LIFT_TIME: f64 = 0.05;

/// Time constant of the swing-foot placement correction, s.
const PLACE_TIME: f64 = 0.05;

/// Time constant in which a landed foot's height correction fades out, s.
const LANDING_FADE: f64 = 0.05;

/// Longest time after its planned contact that a foot not yet measured on the ground keeps
/// its height correction, s.
const LANDING_WAIT: f64 = 0.1;

/// Foot load below which a foot does not count as bearing weight, N.
const MIN_LOAD: f64 = 20.0;

/// Time constant of the foothold-drift estimate, s.
const DRIFT_TIME: f64 = 0.05;

/// The stabiliser's tunables (scenario section `[control]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlParams {
    /// Whether the stabiliser runs (`false`: plain open-loop tracking of the planned angles).
    pub enabled: bool,
    /// k_dcm: gain from the DCM error to the desired-ZMP offset, dimensionless (> 1).
    pub k_dcm: f64,
    /// k_zmp: ZMP-tracking gain, 1/s (trunk target speed per metre of ZMP error).
    pub k_zmp: f64,
    /// k_com: direct DCM feedback on the trunk offset, 1/s (Δ̇ gains −k_com·(ξ − ξ_ref)).
    pub k_com: f64,
    /// T_leak: time constant that pulls the trunk offset back to the plan, s.
    pub leak_time: f64,
    /// Largest horizontal trunk offset, m.
    pub max_offset: f64,
    /// Attitude gain: commanded trunk tilt per radian of measured trunk tilt error.
    pub k_att: f64,
    /// Distance the desired ZMP keeps from the planned support-polygon edge, m.
    pub zmp_inset: f64,
    /// Fraction of the correction's joint rate added to the planned joint velocities, [0, 1].
    pub rate_feed: f64,
    /// Place the swing foot relative to the measured stance foot instead of the trunk.
    pub foot_placement: bool,
    /// With `foot_placement`: also correct the swing foot's height for where the measured
    /// stance foot is (sunk into the soft sole, tilted), so that the heel meets the ground when
    /// planned, not early while still descending.
    pub landing_height: bool,
    /// Add quasi-static feed-forward torques (weight of the distal links against the planned
    /// ground reaction) to the servo.
    pub feedforward: bool,
    /// Swing-foot clearance guard: smallest gap kept between a swinging sole sphere and the
    /// ground, m (0: off).
    pub clearance: f64,
    /// Pivot guard: while a foot is planned to pivot on its toe or heel, lift its target so no
    /// sole sphere is planned below the ground (the paper's splined pivot presses it up to
    /// 2 mm in between its knots, and the stiff servo then loads the pivot).
    pub pivot_guard: bool,
}

impl Default for ControlParams {
    fn default() -> Self {
        ControlParams {
            enabled: true,
            k_dcm: 2.0,
            k_zmp: 10.0,
            k_com: 0.0,
            leak_time: 2.0,
            max_offset: 0.08,
            k_att: 0.0,
            zmp_inset: 0.01,
            rate_feed: 0.0,
            foot_placement: true,
            landing_height: true,
            feedforward: true,
            clearance: 0.01,
            pivot_guard: true,
        }
    }
}

/// What the controller computed on its last tick (for logs and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlTerms {
    /// Desired ZMP p_d, world x–y, m.
    pub zmp_desired: Vector2<f64>,
    /// Measured DCM ξ, world x–y, m.
    pub dcm: Vector2<f64>,
    /// Planned DCM ξ_ref, world x–y, m.
    pub dcm_ref: Vector2<f64>,
    /// Horizontal trunk offset Δ, m.
    pub offset: Vector2<f64>,
    /// Estimated drift of the feet from their planned places, m.
    pub drift: Vector2<f64>,
}

/// The walking controller's state.
#[derive(Debug, Clone)]
pub struct WalkController {
    params: ControlParams,
    gravity: f64,
    dt: f64,
    poses: Vec<Isometry3<f64>>,
    /// World mass centre of every link at `poses` (feed-forward buffer).
    link_coms: Vec<Vector3<f64>>,
    prev_com_ref: Option<Vector3<f64>>,
    offset: Vector2<f64>,
    drift: Vector2<f64>,
    place: [Vector3<f64>; 2],
    /// Per foot: height correction of a swinging foot for the measured stance foot, m.
    landing: [f64; 2],
    /// Per foot: time since its planned contact began, s.
    down_for: [f64; 2],
    prev_correction: [f64; NUM_JOINTS],
    have_prev: bool,
    prev_cd_ref: Option<Vector3<f64>>,
    cdd_ref: Vector3<f64>,
    /// `subtree[l][i]`: link l is distal to actuated joint i.
    subtree: Vec<[bool; NUM_JOINTS]>,
    mass: f64,
    tau_ff: [f64; NUM_JOINTS],
    terrain: Option<Terrain>,
    lift: [f64; 2],
    q: [f64; NUM_JOINTS],
    qd: [f64; NUM_JOINTS],
    terms: ControlTerms,
}

impl WalkController {
    /// A controller for `model` ticking every `dt` seconds under gravity `gravity` (m/s²).
    pub fn new(model: &RobotModel, params: ControlParams, dt: f64, gravity: f64) -> Self {
        WalkController {
            params,
            gravity,
            dt,
            poses: vec![Isometry3::identity(); model.links.len()],
            link_coms: vec![Vector3::zeros(); model.links.len()],
            prev_com_ref: None,
            offset: Vector2::zeros(),
            drift: Vector2::zeros(),
            place: [Vector3::zeros(); 2],
            landing: [0.0; 2],
            down_for: [0.0; 2],
            prev_correction: [0.0; NUM_JOINTS],
            have_prev: false,
            prev_cd_ref: None,
            cdd_ref: Vector3::zeros(),
            subtree: subtrees(model),
            mass: model.total_mass(),
            tau_ff: [0.0; NUM_JOINTS],
            terrain: None,
            lift: [0.0; 2],
            q: [0.0; NUM_JOINTS],
            qd: [0.0; NUM_JOINTS],
            terms: ControlTerms {
                zmp_desired: Vector2::zeros(),
                dcm: Vector2::zeros(),
                dcm_ref: Vector2::zeros(),
                offset: Vector2::zeros(),
                drift: Vector2::zeros(),
            },
        }
    }

    /// Lets the swing-foot clearance guard ([`ControlParams::clearance`]) see the ground.
    pub fn with_terrain(mut self, terrain: &Terrain) -> Self {
        self.terrain = Some(terrain.clone());
        self
    }

    /// Swing-foot clearance guard: raises a swinging foot's target when one of its sole
    /// spheres would enter the ground under it, or come closer than `clearance` to a ground
    /// step (ground within one sphere radius ahead or behind that stands more than
    /// [`EDGE_STEP`] above the plane of the ground under the sphere); with
    /// [`ControlParams::pivot_guard`] also a foot pivoting on its toe or heel whose planned
    /// spheres dip below the ground. The lift rises with the need at most [`LIFT_RATE`] and
    /// decays with [`LIFT_TIME`].
    fn guard_clearance(&mut self, model: &RobotModel, r: &PatternSample) {
        let Some(terrain) = &self.terrain else {
            return;
        };
        let c = self.params.clearance;
        let decay = (self.dt / LIFT_TIME).min(1.0);
        for i in 0..2 {
            let mut need = 0.0f64;
            // A foot pivoting on its toe or heel: the paper's splined path presses the pivot
            // up to 2 mm into the ground between its knots (`docs/control.md` *Pivot guard*);
            // the servo would push it there and load the pivot. A swinging foot: also kept
            // `c` above ground steps.
            let pivoting = self.params.pivot_guard
                && matches!(r.feet[i].contact, Contact::Toe | Contact::Heel);
            let swinging = r.feet[i].contact == Contact::Air && c > 0.0;
            if pivoting || swinging {
                let pose = shifted(&r.feet[i].world_from_foot, &self.place[i]);
                for sphere in &model.links[model.feet[i]].contacts {
                    let p = pose * nalgebra::Point3::from(sphere.center);
                    let low = p.z - sphere.radius;
                    let ground = terrain.surface(p.x, p.y);
                    let under = ground.z;
                    need = need.max(under - low);
                    if !swinging {
                        continue;
                    }
                    for dx in [-sphere.radius, sphere.radius] {
                        // A ground step within the sphere's reach (ground above the plane
                        // under the sphere: a slope is no step): keep `c` above its top.
                        let h = terrain.height(p.x + dx, p.y);
                        if h > under + ground.slope.tan() * dx + EDGE_STEP {
                            need = need.max(h + c - low);
                        }
                    }
                }
            }
            self.lift[i] = if need > self.lift[i] {
                // Rising at most LIFT_RATE: a step change of the foot target is a step change
                // of the servo torque (it was 678 N m commanded on the knee at a toe-off).
                need.min(self.lift[i] + LIFT_RATE * self.dt)
            } else {
                self.lift[i] + decay * (need - self.lift[i])
            };
        }
    }

    /// Feed-forward joint torques of the last tick, N m (zero unless
    /// [`ControlParams::feedforward`]).
    pub fn tau_ff(&self) -> &[f64; NUM_JOINTS] {
        &self.tau_ff
    }

    /// Quasi-static feed-forward torques of the planned posture: each leg joint holds the
    /// weight of the links distal to it against the planned ground reaction on its foot. The
    /// reaction is the planned load share `w_i` (see [`planned_load_share`]) of
    /// `m·(g ẑ + c̈_ref)` (c̈_ref: the planned CoM acceleration, low-passed 20 ms), acting at
    /// the foot's share of the planned ZMP (both feet's centres of pressure shifted from their
    /// ankles by the planned ZMP's offset from the load-weighted ankle point). For joint i with
    /// axis `a` through `o`: `τ_i = −a · [Σ_distal (c_l − o) × m_l·g⃗ + (p_f − o) × F_f]`.
    /// A swinging foot has no reaction, so its leg gets pure gravity compensation.
    fn feedforward(&mut self, model: &RobotModel, r: &PatternSample, w: [f64; 2]) {
        // Every link's mass centre once (the joint loop below visits each up to 12 times).
        for (l, c) in self.link_coms.iter_mut().enumerate() {
            *c = model.link_com_world(l, &self.poses);
        }
        let g_vec = Vector3::new(0.0, 0.0, -self.gravity);
        let f_tot = self.mass * (self.cdd_ref - g_vec);
        let centre = w[0] * r.feet[0].ankle + w[1] * r.feet[1].ankle;
        let shift = r.zmp - centre;
        for i in 0..NUM_JOINTS {
            let joint = model.actuated_joint(i);
            let child = &self.poses[joint.child];
            let o = child.translation.vector;
            let a = child.rotation * joint.axis.into_inner();
            let mut m = Vector3::zeros();
            for (l, link) in model.links.iter().enumerate() {
                if self.subtree[l][i] {
                    m += (self.link_coms[l] - o).cross(&(link.mass * g_vec));
                }
            }
            let side = i / 6;
            if w[side] > 0.0 {
                let mut p_f = r.feet[side].ankle + shift;
                p_f.z = r.zmp.z;
                m += (p_f - o).cross(&(w[side] * f_tot));
            }
            self.tau_ff[i] = -a.dot(&m);
        }
    }

    /// The parameters it runs with.
    pub fn params(&self) -> &ControlParams {
        &self.params
    }

    /// The terms of the last tick.
    pub fn terms(&self) -> &ControlTerms {
        &self.terms
    }

    /// One control tick: the servo targets (angles, rad; velocities, rad/s) for the
    /// planned sample `r` and the measured state `st`.
    pub fn update(
        &mut self,
        model: &RobotModel,
        r: &PatternSample,
        st: &SimState,
    ) -> ([f64; NUM_JOINTS], [f64; NUM_JOINTS]) {
        self.q = r.q;
        self.qd = r.qd;
        self.tau_ff = [0.0; NUM_JOINTS];
        let (c_ref, cd_ref) = self.planned_com(model, r);
        let share = planned_load_share(r);
        if self.params.feedforward {
            self.feedforward(model, r, share);
        }
        if !self.params.enabled {
            return (self.q, self.qd);
        }
        self.estimate_drift(model, r, st, share);
        let trunk = self.balance(r, st, c_ref, cd_ref);
        if self.params.foot_placement {
            self.place_swing_foot(model, r, st, share);
        }
        self.guard_clearance(model, r);
        self.leg_targets(model, r, &trunk);
        self.feed_correction_rate(r);
        (self.q, self.qd)
    }

    /// The planned whole-body centre of mass and its velocity (backward difference over one
    /// tick); updates the low-passed planned CoM acceleration of the feed-forward.
    fn planned_com(
        &mut self,
        model: &RobotModel,
        r: &PatternSample,
    ) -> (Vector3<f64>, Vector3<f64>) {
        model.forward_kinematics_into(&r.world_from_trunk, &r.q, &mut self.poses);
        let c_ref = model.center_of_mass(&self.poses);
        let cd_ref = match self.prev_com_ref {
            Some(p) => (c_ref - p) / self.dt,
            None => Vector3::zeros(),
        };
        self.prev_com_ref = Some(c_ref);
        if let Some(prev) = self.prev_cd_ref {
            let a = (self.dt / ACC_TIME).min(1.0);
            self.cdd_ref += a * ((cd_ref - prev) / self.dt - self.cdd_ref);
        }
        self.prev_cd_ref = Some(cd_ref);
        (c_ref, cd_ref)
    }

    /// Drift of the robot from the planned footholds: the load-weighted offset of the loaded
    /// feet's ankles from their planned places, low-passed ([`DRIFT_TIME`]). The feedback works
    /// in the frame of the feet, so landing a few centimetres off the plan does not read as a
    /// balance error.
    fn estimate_drift(
        &mut self,
        model: &RobotModel,
        r: &PatternSample,
        st: &SimState,
        share: [f64; 2],
    ) {
        let mut w_sum = 0.0;
        let mut d_sum = Vector2::zeros();
        for side in Side::BOTH {
            let i = side.index();
            if r.feet[i].contact == Contact::Flat && st.foot_wrench_world[i].0.z > MIN_LOAD {
                let a = st.world_from_link[model.feet[i]].translation.vector.xy();
                let b = r.feet[i].world_from_foot.translation.vector.xy();
                w_sum += share[i];
                d_sum += share[i] * (a - b);
            }
        }
        if w_sum > 0.0 {
            let a = (self.dt / DRIFT_TIME).min(1.0);
            self.drift += a * (d_sum / w_sum - self.drift);
        }
    }

    /// The stabiliser: DCM feedback to a desired ZMP, ZMP tracking and DCM feedback moving the
    /// trunk (the integrated offset Δ), trunk attitude feedback. Returns the corrected trunk
    /// pose and records the tick's [`ControlTerms`].
    fn balance(
        &mut self,
        r: &PatternSample,
        st: &SimState,
        c_ref: Vector3<f64>,
        cd_ref: Vector3<f64>,
    ) -> Isometry3<f64> {
        let p = self.params;
        let z_c = (c_ref.z - r.zmp.z).max(0.1);
        let omega = (self.gravity / z_c).sqrt();
        let xi_ref = c_ref.xy() + cd_ref.xy() / omega;
        let xi = st.com.xy() - self.drift + st.com_velocity.xy() / omega;
        let mut p_d = r.zmp.xy() + p.k_dcm * (xi - xi_ref);
        p_d = clamp_into(&r.support_polygon, p_d.into(), p.zmp_inset).into();
        // The measured ZMP is clamped like the desired one: when both sit on the sole's edge
        // (the foot tipping) the ZMP term stops, instead of winding the offset up by the
        // inset, and the DCM term alone pulls the trunk back over the feet.
        let zmp_term = match st.zmp {
            Some(z) => {
                let pm: Vector2<f64> = clamp_into(
                    &r.support_polygon,
                    (z.xy() - self.drift).into(),
                    p.zmp_inset,
                )
                .into();
                p.k_zmp * (pm - p_d)
            }
            None => Vector2::zeros(),
        };
        let dcm_term = -p.k_com * (xi - xi_ref);
        self.offset += self.dt * (zmp_term + dcm_term - self.offset / p.leak_time);
        let n = self.offset.norm();
        if n > p.max_offset {
            self.offset *= p.max_offset / n;
        }
        self.terms = ControlTerms {
            zmp_desired: p_d,
            dcm: xi,
            dcm_ref: xi_ref,
            offset: self.offset,
            drift: self.drift,
        };
        // Trunk attitude error (roll, pitch) in world axes.
        let r_err = st.world_from_trunk.rotation * r.world_from_trunk.rotation.inverse();
        let e = r_err.scaled_axis();
        let tilt =
            UnitQuaternion::from_scaled_axis(Vector3::new(-p.k_att * e.x, -p.k_att * e.y, 0.0));
        let mut trunk = r.world_from_trunk;
        trunk.translation = Translation3::from(
            trunk.translation.vector + Vector3::new(self.offset.x, self.offset.y, 0.0),
        );
        trunk.rotation = tilt * trunk.rotation;
        trunk
    }

    /// Joint targets: the leg IK from the corrected `trunk` to the planned feet shifted by the
    /// swing-foot placement and lifted by the clearance guard (a leg whose IK fails keeps its
    /// planned angles).
    fn leg_targets(&mut self, model: &RobotModel, r: &PatternSample, trunk: &Isometry3<f64>) {
        let trunk_inv = trunk.inverse();
        for side in Side::BOTH {
            let k = side.index();
            let by = self.place[k] + Vector3::new(0.0, 0.0, self.lift[k] + self.landing[k]);
            let tf = trunk_inv * shifted(&r.feet[k].world_from_foot, &by);
            if let Ok(qs) = model.leg_ik_unlimited(side, &tf) {
                let k = side.index() * 6;
                self.q[k..k + 6].copy_from_slice(&qs);
            }
        }
    }

    /// The correction's own rate joins the planned velocity, so the servo's damping does not
    /// resist the stabiliser's motion.
    fn feed_correction_rate(&mut self, r: &PatternSample) {
        let p = self.params;
        for i in 0..NUM_JOINTS {
            let c = self.q[i] - r.q[i];
            if self.have_prev {
                self.qd[i] += p.rate_feed * (c - self.prev_correction[i]) / self.dt;
            }
            self.prev_correction[i] = c;
        }
        self.have_prev = true;
    }

    /// Swing-foot placement: the commanded feet are the planned ones shifted by `place[i]`
    /// (plan frame). While a foot swings, its shift is driven (time constant
    /// [`PLACE_TIME`]) so that, with the stance foot where it really is (tilted, slipped) and
    /// the joints at their targets, it would land at its planned place (horizontally; heights
    /// stay those of the plan frame). Until the physics fix of issue 12 it aimed at the
    /// planned step from the real stance foot and took back only 30 % of that foot's offset
    /// per step; with the fixed simulator that left the footholds up to 28 mm behind the plan
    /// and the measured ZMP 13 mm behind the planned one on average (docs/control.md). The shifts are re-centred every tick on their
    /// mean weighted by [`planned_load_share`]: the trunk, commanded without a shift, thereby
    /// keeps its planned place relative to the foot that bears the weight, and moves smoothly
    /// to the new foot's frame across double support.
    fn place_swing_foot(
        &mut self,
        model: &RobotModel,
        r: &PatternSample,
        st: &SimState,
        w: [f64; 2],
    ) {
        let w_sum = w[0] + w[1];
        if w_sum <= 0.0 {
            return;
        }
        let anchor = (w[0] * self.place[0] + w[1] * self.place[1]) / w_sum;
        self.place[0] -= anchor;
        self.place[1] -= anchor;
        let a = (self.dt / PLACE_TIME).min(1.0);
        let fade = (self.dt / LANDING_FADE).min(1.0);
        for i in 0..2 {
            let s = 1 - i;
            if r.feet[i].contact != Contact::Air {
                // Planned down: the height correction stays until the foot is measured on the
                // ground (it puts the foot where the plan has it, relative to the real stance
                // foot), at most LANDING_WAIT, then fades out over the weight transfer.
                self.down_for[i] += self.dt;
                let touching = st
                    .contacts
                    .iter()
                    .any(|c| c.side.index() == i && c.in_contact);
                if touching || self.down_for[i] > LANDING_WAIT {
                    self.landing[i] -= fade * self.landing[i];
                }
                continue;
            }
            self.down_for[i] = 0.0;
            if r.feet[s].contact == Contact::Air {
                continue;
            }
            let planned_s = &r.feet[s].world_from_foot;
            let cmd_s = shifted(planned_s, &self.place[s]);
            let up = Vector3::new(0.0, 0.0, self.landing[i]);
            let cmd_i = shifted(&r.feet[i].world_from_foot, &(self.place[i] + up));
            let actual_s = &st.world_from_link[model.feet[s]];
            let predicted = actual_s * cmd_s.inverse() * cmd_i;
            let e = r.feet[i].world_from_foot.translation.vector - predicted.translation.vector;
            // The horizontal part moves the foot in the place vector, which is re-centred on
            // the loaded foot (so the trunk follows); the height part only the swing foot.
            self.place[i] += a * Vector3::new(e.x, e.y, 0.0);
            if self.params.landing_height {
                self.landing[i] += a * e.z;
            }
        }
    }
}

/// Planned share of the weight on each foot: 0 for a swinging foot, otherwise split by the
/// planned ZMP's distance to the two ankles (the nearer foot bears more). Smooth in time,
/// unlike the measured forces, so it can weight commands without feeding contact noise back.
fn planned_load_share(r: &PatternSample) -> [f64; 2] {
    let on = [0, 1].map(|i| r.feet[i].contact != Contact::Air);
    match on {
        [true, false] => [1.0, 0.0],
        [false, true] => [0.0, 1.0],
        [false, false] => [0.0, 0.0],
        [true, true] => {
            let d = [0, 1].map(|i| (r.feet[i].ankle.xy() - r.zmp.xy()).norm());
            let sum = d[0] + d[1];
            if sum < 1e-9 {
                [0.5, 0.5]
            } else {
                [d[1] / sum, d[0] / sum]
            }
        }
    }
}

/// `out[l][i]`: link `l` lies in the subtree of actuated joint `i`'s child.
fn subtrees(model: &RobotModel) -> Vec<[bool; NUM_JOINTS]> {
    let mut out = vec![[false; NUM_JOINTS]; model.links.len()];
    for i in 0..NUM_JOINTS {
        let top = model.actuated_joint(i).child;
        for (l, row) in out.iter_mut().enumerate() {
            let mut k = l;
            row[i] = loop {
                if k == top {
                    break true;
                }
                match model.links[k].parent_joint {
                    Some(pj) => k = model.joints[pj].parent,
                    None => break false,
                }
            };
        }
    }
    out
}

/// `pose` moved by `by` (world axes).
fn shifted(pose: &Isometry3<f64>, by: &Vector3<f64>) -> Isometry3<f64> {
    let mut p = *pose;
    p.translation.vector += by;
    p
}
