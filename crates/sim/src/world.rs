//! A [`Mechanism`] standing on a [`Terrain`]: what every engine shares — the ground contact
//! (App. C's law at every sole point, its damping solved semi-implicitly in contact space), the
//! joint springs, the joint torques and the measurement — over the equations of motion of the
//! chosen engine, reached only through [`Dynamics`] (`dynamics.rs`; the engines in `tree.rs`
//! and `rapier.rs`).

use model::Terrain;
use nalgebra::{DMatrix, Isometry3, Matrix3, Vector3};

use crate::config::Engine;
use crate::contact::{ContactParams, ContactPoint};
use crate::dense::{lu_factor, lu_solve};
use crate::dynamics::{self, Dynamics};
use crate::error::SimError;
use crate::mechanism::Mechanism;
use crate::sole::{Shape, sole_points};

/// A contact point (a sole sphere or a layer point, [`crate::sole`]) as the world tests it.
#[derive(Debug, Clone, Copy)]
struct SphereRef {
    body: usize,
    center: Vector3<f64>,
    shape: Shape,
    /// Bristle stiffness and damping of this point, N/m and N·s/m.
    kb: f64,
    cb: f64,
}

/// Per-sphere quantities of the current step, before the implicit solve.
#[derive(Debug, Clone, Copy, Default)]
struct Pre {
    /// Ground point where the force acts.
    p: Vector3<f64>,
    /// Upward ground normal.
    n: Vector3<f64>,
    /// Elastic normal force, N.
    elastic: f64,
    /// Bristle spring force (tangential), N.
    spring_t: Vector3<f64>,
    /// Damping force (normal bracket part + bristle damping), N.
    damp: Vector3<f64>,
    /// Lever from the body's centre of mass to `p`.
    r: Vector3<f64>,
    /// Velocity of the body at `p`.
    v: Vector3<f64>,
    /// The point's shape (its damping law) and bristle damping, N·s/m.
    shape: Shape,
    cb: f64,
}

/// Reusable buffers of the contact-space solve (no per-step allocation).
#[derive(Debug)]
struct Scratch {
    active: Vec<usize>,
    pre: Vec<Pre>,
    /// Distinct bodies carrying touching spheres.
    bodies: Vec<usize>,
    /// Body slot of each touching sphere.
    slot: Vec<usize>,
    /// Body-space inverse inertia J_b·M⁻¹·J_bᵀ.
    wb: DMatrix<f64>,
    /// Wb compact row-major.
    wbc: Vec<f64>,
    /// Body-space matrix S = dt·Tᵀ·D·T.
    s: Vec<f64>,
    /// D = ∂g/∂u per touching sphere at the current iterate.
    dm: Vec<Matrix3<f64>>,
    /// Body-space vectors: y (first half) and z / x (second half) in `y`, z in `z`.
    y: Vec<f64>,
    z: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    /// Newton iterate: stacked damping forces.
    f: Vec<f64>,
    /// Line-search trial iterate.
    ft: Vec<f64>,
    /// Pivot rows of the LU factors.
    piv: Vec<usize>,
    /// Residual.
    r: Vec<f64>,
    /// Per sphere: the damping force of the previous step's solve, if the sphere was touching
    /// then (the Newton warm start).
    prev_damp: Vec<Option<Vector3<f64>>>,
}

/// A simulated [`Mechanism`] standing on a [`Terrain`].
pub struct World {
    /// The engine's equations of motion.
    dynamics: Box<dyn Dynamics>,
    nbodies: usize,
    njoints: usize,
    ndofs: usize,
    spheres: Vec<SphereRef>,
    anchors: Vec<Option<Vector3<f64>>>,
    contacts: Vec<ContactPoint>,
    masses: Vec<f64>,
    coms: Vec<Vector3<f64>>,
    inertias: Vec<Matrix3<f64>>,
    gravity: Vector3<f64>,
    terrain: Terrain,
    params: ContactParams,
    dt: f64,
    t: f64,
    steps: u64,
    implicit_solves: u64,
    newton_iterations: u64,
    /// Why the last step could not be taken (the engine's [`Dynamics::begin_step`] refused,
    /// e.g. the tree engine's mass matrix not positive definite, as from a non-finite state);
    /// the state is then the one before that step.
    failure: Option<&'static str>,
    scratch: Scratch,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("engine", &self.engine())
            .field("bodies", &self.nbodies)
            .field("joints", &self.njoints)
            .field("spheres", &self.spheres.len())
            .field("ndofs", &self.ndofs)
            .field("dt", &self.dt)
            .field("t", &self.t)
            .finish_non_exhaustive()
    }
}

/// `iso` applied to the point `p`.
fn point(iso: &Isometry3<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    iso.transform_point(&nalgebra::Point3::from(*p)).coords
}

impl World {
    /// Builds the world on the default engine ([`Engine::default`]); see [`World::new_with`].
    pub fn new(
        mech: &Mechanism,
        terrain: &Terrain,
        params: ContactParams,
        dt: f64,
        gravity: f64,
        world_from_root: &Isometry3<f64>,
        q0: &[f64],
    ) -> Result<World, SimError> {
        World::new_with(
            Engine::default(),
            mech,
            terrain,
            params,
            dt,
            gravity,
            world_from_root,
            q0,
        )
    }

    /// Builds the world on `engine`. `q0[k]` is the angle of the `k`-th revolute joint in body
    /// order ([`Mechanism::revolute_bodies`]); the root is placed at `world_from_root`; all
    /// velocities start at zero.
    #[allow(clippy::too_many_arguments)]
    pub fn new_with(
        engine: Engine,
        mech: &Mechanism,
        terrain: &Terrain,
        params: ContactParams,
        dt: f64,
        gravity: f64,
        world_from_root: &Isometry3<f64>,
        q0: &[f64],
    ) -> Result<World, SimError> {
        mech.validate()?;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SimError::Config {
                field: "dt",
                value: dt,
                message: "the time step must be positive".into(),
            });
        }
        let revs = mech.revolute_bodies();
        if q0.len() != revs.len() {
            return Err(SimError::Config {
                field: "q0.len",
                value: q0.len() as f64,
                message: format!("the mechanism has {} revolute joints", revs.len()),
            });
        }
        let n = mech.bodies.len();
        let dynamics = dynamics::build(engine, mech, dt, gravity, world_from_root, q0)?;
        let ndofs = dynamics.ndofs();
        let mut spheres = Vec::new();
        let mut contacts = Vec::new();
        for (b, spec) in mech.bodies.iter().enumerate() {
            for (k, s) in sole_points(&spec.spheres, &params.sole).iter().enumerate() {
                spheres.push(SphereRef {
                    body: b,
                    center: s.center,
                    shape: s.shape,
                    kb: params.friction.stiffness * s.friction_share,
                    cb: params.friction.damping * s.friction_share,
                });
                contacts.push(ContactPoint {
                    side: spec.side,
                    sphere: k,
                    body: b,
                    in_contact: false,
                    position: Vector3::zeros(),
                    penetration: 0.0,
                    normal: Vector3::z(),
                    force: Vector3::zeros(),
                    sliding: false,
                });
            }
        }
        let ns = spheres.len();
        let nbs = mech.bodies.iter().filter(|b| !b.spheres.is_empty()).count();
        let scratch = Scratch {
            active: Vec::with_capacity(ns),
            pre: vec![Pre::default(); ns],
            bodies: Vec::with_capacity(nbs),
            slot: vec![0; ns],
            wb: DMatrix::zeros(6 * nbs, 6 * nbs),
            wbc: vec![0.0; 36 * nbs * nbs],
            s: vec![0.0; 36 * nbs * nbs],
            dm: vec![Matrix3::zeros(); ns],
            y: vec![0.0; 12 * nbs],
            z: vec![0.0; 6 * nbs],
            a: vec![0.0; 36 * nbs * nbs],
            b: vec![0.0; 3 * ns],
            f: vec![0.0; 3 * ns],
            ft: vec![0.0; 3 * ns],
            piv: vec![0; 6 * nbs],
            r: vec![0.0; 3 * ns],
            prev_damp: vec![None; ns],
        };
        let mut world = World {
            dynamics,
            nbodies: n,
            njoints: revs.len(),
            ndofs,
            anchors: vec![None; ns],
            spheres,
            contacts,
            masses: mech.bodies.iter().map(|b| b.mass).collect(),
            coms: mech.bodies.iter().map(|b| b.com).collect(),
            inertias: mech.bodies.iter().map(|b| b.inertia).collect(),
            gravity: Vector3::new(0.0, 0.0, -gravity),
            terrain: terrain.clone(),
            params,
            dt,
            t: 0.0,
            steps: 0,
            implicit_solves: 0,
            newton_iterations: 0,
            failure: None,
            scratch,
        };
        world.update_geometry();
        Ok(world)
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Simulated time, s.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Number of revolute joints.
    pub fn num_joints(&self) -> usize {
        self.njoints
    }

    /// Number of bodies.
    pub fn num_bodies(&self) -> usize {
        self.nbodies
    }

    /// Generalised velocity dimension of the multibody (6 + joints for a free root).
    pub fn ndofs(&self) -> usize {
        self.ndofs
    }

    /// The engine that steps the equations of motion.
    pub fn engine(&self) -> Engine {
        self.dynamics.engine()
    }

    /// The contact parameters in use.
    pub fn contact_params(&self) -> &ContactParams {
        &self.params
    }

    /// One entry per contact sphere (body order, then sphere order): the forces applied in the
    /// last step, computed from the poses at the start of that step.
    pub fn contacts(&self) -> &[ContactPoint] {
        &self.contacts
    }

    /// Why the last [`World::step`] could not be taken, if it could not (the state is then the
    /// one before it, and the time did not advance).
    pub fn failure(&self) -> Option<&'static str> {
        self.failure
    }

    /// Diagnostics of the semi-implicit damping: (number of contact-space solves, total
    /// Newton iterations including the final convergence check).
    pub fn implicit_stats(&self) -> (u64, u64) {
        (self.implicit_solves, self.newton_iterations)
    }

    /// Angle of revolute joint `k`, rad (not wrapped).
    pub fn q(&self, k: usize) -> f64 {
        self.dynamics.q(k)
    }

    /// Angular velocity of revolute joint `k`, rad/s.
    pub fn qd(&self, k: usize) -> f64 {
        self.dynamics.qd(k)
    }

    /// World-frame axis of revolute joint `k`.
    pub fn joint_axis(&self, k: usize) -> Vector3<f64> {
        self.dynamics.joint_axis(k)
    }

    /// `world_from_body` of body `b`.
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        self.dynamics.body_pose(b)
    }

    /// World position of body `b`'s centre of mass, m.
    pub fn body_com(&self, b: usize) -> Vector3<f64> {
        self.dynamics.body_com(b)
    }

    /// Linear velocity of body `b`'s centre of mass and its angular velocity, world frame.
    pub fn body_velocity(&self, b: usize) -> (Vector3<f64>, Vector3<f64>) {
        self.dynamics.body_velocity(b)
    }

    /// The engine, for its own tests.
    #[cfg(test)]
    pub(crate) fn engine_ref<E: 'static>(&self) -> &E {
        let engine: &dyn std::any::Any = self.dynamics.as_ref();
        engine.downcast_ref().expect("the engine asked for")
    }

    /// The engine, for its own tests.
    #[cfg(test)]
    pub(crate) fn engine_mut<E: 'static>(&mut self) -> &mut E {
        let engine: &mut dyn std::any::Any = self.dynamics.as_mut();
        engine.downcast_mut().expect("the engine asked for")
    }

    /// Velocity of the world point `p` moving with body `b`.
    fn velocity_at_point(&self, b: usize, p: &Vector3<f64>) -> Vector3<f64> {
        self.dynamics.velocity_at_point(b, p)
    }

    /// Mass of body `b`, kg.
    pub fn body_mass(&self, b: usize) -> f64 {
        self.masses[b]
    }

    /// World-frame inertia of body `b` about its centre of mass, kg·m².
    pub fn body_inertia_world(&self, b: usize) -> Matrix3<f64> {
        let r = self.body_pose(b).rotation.to_rotation_matrix();
        r.matrix() * self.inertias[b] * r.matrix().transpose()
    }

    /// Sets the velocity of a standalone body (a mechanism without joints, such as
    /// [`Mechanism::block`]): centre-of-mass linear and angular velocity, world frame.
    /// Bodies that belong to a multibody are left untouched (returns `false`).
    pub fn set_body_velocity(&mut self, b: usize, lin: &Vector3<f64>, ang: &Vector3<f64>) -> bool {
        self.dynamics.set_body_velocity(b, lin, ang)
    }

    /// Sets the velocities of a multibody: the free root's mass-centre linear velocity and
    /// angular velocity (world frame, m/s and rad/s; ignored for a fixed root) and the rate of
    /// every revolute joint (rad/s, revolute-joint order). The bodies' velocities
    /// ([`World::body_velocity`]) follow at once on the tree engine and at the next
    /// [`World::step`] on rapier. Returns `false` (and changes nothing) without a multibody or
    /// if `qd` is not one rate per joint.
    pub fn set_velocities(&mut self, lin: &Vector3<f64>, ang: &Vector3<f64>, qd: &[f64]) -> bool {
        qd.len() == self.njoints && self.dynamics.set_velocities(lin, ang, qd)
    }

    /// Sets the implicit joint spring and damper on revolute joint `k`: generalised force
    /// −kp·(q − q_ref) − kd·q̇, integrated backward-Euler inside the multibody solve (the force
    /// actually applied over a step is −kp·(q_{n+1} − q_ref) − kd·q̇_{n+1}). `kp = kd = 0`
    /// removes it. No effect on mechanisms without a multibody.
    pub fn set_joint_spring(&mut self, k: usize, kp: f64, q_ref: f64, kd: f64) {
        self.dynamics.set_joint_spring(k, kp, q_ref, kd);
    }

    /// Sets the armature (reflected rotor inertia, kg m²) of revolute joint `k`: added to its
    /// diagonal entry of the mass matrix, as MuJoCo's `armature`. No effect on mechanisms
    /// without a multibody.
    pub fn set_joint_armature(&mut self, k: usize, a: f64) {
        self.dynamics.set_joint_armature(k, a);
    }

    /// Advances one step with joint torques `tau` (N·m, revolute-joint order): computes the
    /// contact forces from the current state, applies them and the torques, and steps the
    /// engine. If the engine refuses the step ([`World::failure`]), the state is unchanged.
    ///
    /// # Panics
    /// If `tau` is shorter than [`World::num_joints`].
    pub fn step(&mut self, tau: &[f64]) {
        // The engine's start-of-step state (the tree's M̃ and Jacobians) serves the contact
        // solve and the step.
        if let Err(why) = self.dynamics.begin_step(self.dt) {
            self.failure = Some(why);
            return;
        }
        self.compute_contacts();
        for c in &self.contacts {
            if c.in_contact {
                self.dynamics
                    .add_force_at_point(c.body, &c.force, &c.position);
            }
        }
        self.dynamics.add_joint_torques(&tau[..self.njoints]);
        self.dynamics.advance(self.dt, &self.gravity);
        self.t += self.dt;
        self.steps += 1;
    }

    /// Fills the contact geometry (position, penetration, normal) of every sphere for the
    /// current poses, without forces (used at construction, before any step).
    fn update_geometry(&mut self) {
        for i in 0..self.spheres.len() {
            let s = self.spheres[i];
            let pose = self.body_pose(s.body);
            let c = point(&pose, &s.center);
            let surf = self.terrain.surface(c.x, c.y);
            let d = (c.z - surf.z) * surf.normal.z;
            let cp = &mut self.contacts[i];
            cp.position = c - d * surf.normal;
            cp.normal = surf.normal;
            cp.penetration = s.shape.radius() - d;
            cp.in_contact = false;
            cp.force = Vector3::zeros();
            cp.sliding = false;
        }
    }

    /// The contact law for every sphere at the current state, with the damping terms solved
    /// semi-implicitly in contact space when enabled.
    fn compute_contacts(&mut self) {
        let p = self.params;
        self.scratch.active.clear();
        for i in 0..self.spheres.len() {
            let s = self.spheres[i];
            let pose = self.body_pose(s.body);
            let c = point(&pose, &s.center);
            let surf = self.terrain.surface(c.x, c.y);
            let n = surf.normal;
            let d = (c.z - surf.z) * n.z;
            let delta = s.shape.radius() - d;
            let (kb, cb) = (s.kb, s.cb);
            let cp = &mut self.contacts[i];
            cp.position = c - d * n;
            cp.normal = n;
            cp.penetration = delta;
            cp.sliding = false;
            if delta <= 0.0 {
                cp.in_contact = false;
                cp.force = Vector3::zeros();
                self.anchors[i] = None;
                self.scratch.prev_damp[i] = None;
                continue;
            }
            cp.in_contact = true;
            let pt = cp.position;
            let v = self.velocity_at_point(s.body, &pt);
            let vn = v.dot(&n);
            let v_p = -vn;
            let nf = p.normal_force(s.shape, delta, v_p);
            let vt = v - vn * n;
            let anchor = *self.anchors[i].get_or_insert(pt);
            let z = pt - anchor;
            let zt = z - z.dot(&n) * n;
            let pre = &mut self.scratch.pre[i];
            pre.p = pt;
            pre.n = n;
            pre.elastic = nf.elastic;
            pre.spring_t = -kb * zt;
            pre.damp = (nf.total - nf.elastic) * n - cb * vt;
            let com = point(&pose, &self.coms[s.body]);
            pre.r = pt - com;
            pre.v = v;
            pre.shape = s.shape;
            pre.cb = cb;
            self.scratch.active.push(i);
        }
        if p.implicit_damping && !self.scratch.active.is_empty() && self.steps > 0 {
            self.implicit_damping();
        }
        for &i in &self.scratch.active {
            let pre = &self.scratch.pre[i];
            let n = pre.n;
            let mut fnorm = pre.elastic + pre.damp.dot(&n);
            if p.clips(pre.shape) {
                fnorm = fnorm.max(0.0);
            }
            let mut ft = pre.spring_t + (pre.damp - pre.damp.dot(&n) * n);
            let limit = p.mu * fnorm.max(0.0);
            let mag = ft.norm();
            let cp = &mut self.contacts[i];
            if mag > limit {
                ft *= if mag > 0.0 { limit / mag } else { 0.0 };
                // Drag the anchor so that the bristle spring alone carries the sliding force.
                self.anchors[i] = Some(pre.p + ft / self.spheres[i].kb);
                cp.sliding = true;
            }
            cp.force = fnorm * n + ft;
        }
    }

    /// Replaces the explicit damping forces by the solution f of f = g(v + dt·W·f), where g is
    /// the damping law and W = J·M⁻¹·Jᵀ the contact-space inverse inertia: the damping force
    /// evaluated at the velocity it itself produces by the end of the step (backward Euler
    /// for the damping, explicit for the elastic part), by warm-started Newton (see below).
    fn implicit_damping(&mut self) {
        let sc = &mut self.scratch;
        let m = sc.active.len();
        let nn = 3 * m;
        // Distinct bodies among the touching spheres, and each sphere's slot.
        sc.bodies.clear();
        for a in 0..m {
            let body = self.spheres[sc.active[a]].body;
            let slot = match sc.bodies.iter().position(|&b| b == body) {
                Some(k) => k,
                None => {
                    sc.bodies.push(body);
                    sc.bodies.len() - 1
                }
            };
            sc.slot[a] = slot;
        }
        let nb = sc.bodies.len();
        let n6 = 6 * nb;
        // Body-space inverse inertia Wb (6 rows per body: mass-centre velocity, angular
        // velocity): J_b·M⁻¹·J_bᵀ for multibody links, diag(I/m, I_w⁻¹) for standalone bodies.
        sc.wb.fill(0.0);
        {
            let mut wb = sc.wb.view_mut((0, 0), (n6, n6));
            if !self.dynamics.inverse_inertia(&sc.bodies, &mut wb) {
                return;
            }
        }
        // Compact row-major copy of Wb for the Newton loop.
        for r in 0..n6 {
            for c in 0..n6 {
                sc.wbc[r * n6 + c] = sc.wb[(r, c)];
            }
        }
        // Newton on R(f) = f − g(v + dt·W·f), W = T·Wb·Tᵀ with T_a = [I, −[r_a]×] (the
        // velocity of sphere a's contact point from its body's (v, ω)): the damping force
        // evaluated at the velocity it produces by the end of the step, with a backtracking
        // line search on |R|² (the bracket saturates at v_t, where plain Newton cycles). The
        // Newton matrix I − dt·D·W is inverted through the Woodbury identity in body space (6
        // per body instead of 3 per sphere). Warm start: a sphere that was touching in the
        // previous step starts from the damping force solved then (it changes little from step
        // to step), a new one from the explicit force g(v).
        let dt = self.dt;
        let params = self.params;
        for a in 0..m {
            let i = sc.active[a];
            let f0 = match sc.prev_damp[i] {
                Some(f) => f,
                None => damping(&params, &sc.pre[i], &sc.pre[i].v).0,
            };
            for r in 0..3 {
                sc.f[3 * a + r] = f0[r];
            }
        }
        let ws = Work {
            pre: &sc.pre,
            active: &sc.active,
            slot: &sc.slot,
            wb: &sc.wbc[..n6 * n6],
            n6,
            dt,
            params: &params,
        };
        let mut norm = ws.residual(&sc.f, &mut sc.r, &mut sc.dm, &mut sc.y, &mut sc.z);
        self.implicit_solves += 1;
        for _ in 0..NEWTON_ITERATIONS {
            self.newton_iterations += 1;
            let f_max = sc.f[..nn].iter().fold(0.0f64, |x, v| x.max(v.abs()));
            if norm.sqrt() <= NEWTON_TOLERANCE * (1.0 + f_max) {
                break;
            }
            // Full Newton (a chord variant that kept the first factor converged too slowly at
            // the bracket's saturation and let the feet chatter).
            if !ws.newton_step(
                &sc.r,
                &sc.dm,
                &mut sc.s,
                &mut sc.a,
                &mut sc.piv,
                &mut sc.y,
                &mut sc.b,
            ) {
                break;
            }
            let mut step = 1.0;
            let mut accepted = false;
            for _ in 0..LINE_SEARCH_HALVINGS {
                for k in 0..nn {
                    sc.ft[k] = sc.f[k] + step * sc.b[k];
                }
                let trial = ws.residual(&sc.ft, &mut sc.r, &mut sc.dm, &mut sc.y, &mut sc.z);
                if trial < (1.0 - 1e-4 * step) * norm {
                    accepted = true;
                    norm = trial;
                    break;
                }
                step *= 0.5;
            }
            if !accepted {
                break;
            }
            sc.f[..nn].copy_from_slice(&sc.ft[..nn]);
        }
        if sc.f[..nn].iter().all(|v| v.is_finite()) {
            for (a, &i) in sc.active.iter().enumerate() {
                let f = Vector3::new(sc.f[3 * a], sc.f[3 * a + 1], sc.f[3 * a + 2]);
                sc.pre[i].damp = f;
                sc.prev_damp[i] = Some(f);
            }
        } else {
            for &i in &sc.active {
                sc.prev_damp[i] = None;
            }
        }
    }
}

/// Read-only data of one semi-implicit solve.
struct Work<'a> {
    pre: &'a [Pre],
    active: &'a [usize],
    slot: &'a [usize],
    /// Body-space inverse inertia, `n6 × n6` row-major.
    wb: &'a [f64],
    n6: usize,
    dt: f64,
    params: &'a ContactParams,
}

/// T·x for a body 6-vector x = (v, ω) seen at lever `r`: v − r × ω.
fn t_apply(r: &Vector3<f64>, x: &[f64]) -> Vector3<f64> {
    let v = Vector3::new(x[0], x[1], x[2]);
    let w = Vector3::new(x[3], x[4], x[5]);
    v - r.cross(&w)
}

impl Work<'_> {
    /// y = Tᵀ·f (body wrenches about the mass centres), then z = Wb·y.
    fn body_velocity_change(&self, f: &[f64], y: &mut [f64], z: &mut [f64]) {
        let n6 = self.n6;
        y[..n6].fill(0.0);
        for (a, &i) in self.active.iter().enumerate() {
            let fa = Vector3::new(f[3 * a], f[3 * a + 1], f[3 * a + 2]);
            let tq = self.pre[i].r.cross(&fa);
            let k = 6 * self.slot[a];
            for j in 0..3 {
                y[k + j] += fa[j];
                y[k + 3 + j] += tq[j];
            }
        }
        for (row, zr) in z[..n6].iter_mut().enumerate() {
            let wr = &self.wb[row * n6..row * n6 + n6];
            *zr = wr.iter().zip(&y[..n6]).map(|(a, b)| a * b).sum();
        }
    }

    /// R(f) = f − g(v + dt·W·f) into `r` and D = ∂g/∂u at that velocity into `dm`;
    /// returns |R|².
    fn residual(
        &self,
        f: &[f64],
        r: &mut [f64],
        dm: &mut [Matrix3<f64>],
        y: &mut [f64],
        z: &mut [f64],
    ) -> f64 {
        self.body_velocity_change(f, y, z);
        let mut norm = 0.0;
        for (a, &i) in self.active.iter().enumerate() {
            let k = 6 * self.slot[a];
            let u = self.pre[i].v + self.dt * t_apply(&self.pre[i].r, &z[k..k + 6]);
            let (g, d) = damping(self.params, &self.pre[i], &u);
            dm[a] = d;
            for j in 0..3 {
                let res = f[3 * a + j] - g[j];
                r[3 * a + j] = res;
                norm += res * res;
            }
        }
        norm
    }

    /// The Newton step δ = −(I − dt·D·T·Wb·Tᵀ)⁻¹·R into `delta`, by Woodbury:
    /// δ = −R − dt·D·T·x with (I − Wb·S)·x = Wb·Tᵀ·R and S = dt·Tᵀ·D·T (block diagonal).
    /// Returns `false` if the body-space matrix is singular.
    fn newton_step(
        &self,
        r: &[f64],
        dm: &[Matrix3<f64>],
        s: &mut [f64],
        mat: &mut [f64],
        piv: &mut [usize],
        y: &mut [f64],
        delta: &mut [f64],
    ) -> bool {
        let n6 = self.n6;
        // S = dt·Σ_a T_aᵀ·D_a·T_a, with T = [I, K], K = −[r]×:
        // TᵀDT = [[D, D·K], [Kᵀ·D, Kᵀ·D·K]].
        s[..n6 * n6].fill(0.0);
        for (a, &i) in self.active.iter().enumerate() {
            let d = dm[a] * self.dt;
            let kx = -self.pre[i].r.cross_matrix();
            let dk = d * kx;
            let kd = kx.transpose() * d;
            let kdk = kx.transpose() * dk;
            let o = 6 * self.slot[a];
            for p in 0..3 {
                for q in 0..3 {
                    s[(o + p) * n6 + o + q] += d[(p, q)];
                    s[(o + p) * n6 + o + 3 + q] += dk[(p, q)];
                    s[(o + 3 + p) * n6 + o + q] += kd[(p, q)];
                    s[(o + 3 + p) * n6 + o + 3 + q] += kdk[(p, q)];
                }
            }
        }
        // mat = I − Wb·S; S is block diagonal (one 6 × 6 block per body), so column j of S is
        // non-zero only in the rows of j's block (the skipped terms are exact zeros).
        for i in 0..n6 {
            let wr = &self.wb[i * n6..i * n6 + n6];
            for j in 0..n6 {
                let b0 = j - j % 6;
                let mut acc = 0.0;
                for (k, w) in wr.iter().enumerate().skip(b0).take(6) {
                    acc += w * s[k * n6 + j];
                }
                mat[i * n6 + j] = if i == j { 1.0 } else { 0.0 } - acc;
            }
        }
        if !lu_factor(&mut mat[..n6 * n6], &mut piv[..n6], n6) {
            return false;
        }
        // x = (I − Wb·S)⁻¹·Wb·Tᵀ·R (the solve overwrites z with x).
        let (yy, zz) = y.split_at_mut(n6);
        self.body_velocity_change(r, yy, zz);
        lu_solve(&mat[..n6 * n6], &piv[..n6], &mut zz[..n6], n6);
        for (a, &i) in self.active.iter().enumerate() {
            let k = 6 * self.slot[a];
            let tx = t_apply(&self.pre[i].r, &zz[k..k + 6]);
            let corr = dm[a] * tx * self.dt;
            for j in 0..3 {
                delta[3 * a + j] = -r[3 * a + j] - corr[j];
            }
        }
        true
    }
}

/// Halvings of the Newton step tried by the line search.
const LINE_SEARCH_HALVINGS: usize = 12;
/// Newton iterations of the semi-implicit damping solve (at most).
const NEWTON_ITERATIONS: usize = 12;
/// Relative residual at which the Newton iterations stop.
const NEWTON_TOLERANCE: f64 = 1e-7;

/// Damping force of one sphere (normal bracket part + bristle damping) at point velocity `u`,
/// and its derivative ∂f/∂u.
fn damping(params: &ContactParams, pre: &Pre, u: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let n = pre.n;
    let un = u.dot(&n);
    let (fnorm, slope) = params.damping_force(pre.shape, pre.elastic, -un);
    let cb = pre.cb;
    let nn = n * n.transpose();
    (
        fnorm * n - cb * (u - un * n),
        -slope * nn - cb * (Matrix3::identity() - nn),
    )
}
