//! gaitlab's own rigid-body-tree dynamics: the reduced-coordinate equations of motion of a
//! [`Mechanism`] (a free or welded root and revolute / fixed joints), written for trees like the
//! 13-link biped and nothing more general, so that a step costs what the robot needs
//! (`docs/simulator.md`, *Two engines*; `docs/performance.md`).
//!
//! Coordinates: the root pose `world_from_root` and one angle per revolute joint. Generalised
//! velocity `v` (the same convention as rapier's multibody, so both engines read the same):
//! for a free root `v[0..3]` = the root's mass-centre velocity and `v[3..6]` = its angular
//! velocity (world frame), then one rate per revolute joint in body order; a welded root has no
//! root entries.
//!
//! One step of length `dt` (semi-implicit Euler, the scheme MuJoCo's default integrator uses):
//!
//! 1. at the start-of-step state, the joint-space mass matrix
//!    `M = Σ_b J_bᵀ·diag(m_b·I, I_b)·J_b` (`J_b`: mass-centre velocity and angular velocity of
//!    body `b`, world frame), computed by composite rigid bodies (Featherstone's CRBA, about the
//!    root's mass centre), augmented by the implicit joint springs and dampers,
//!    `M̃ = M + dt·diag(k_d) + dt²·diag(k_p)`, and factorised as `M̃ = U·Uᵀ` from the leaves to
//!    the root on the tree's sparsity pattern, without fill-in ([`Tree::prepare`]; the contact
//!    solve takes the contact bodies' `J_b·M̃⁻¹·J_bᵀ` from here, [`Tree::inverse_inertia`]);
//! 2. the generalised force `Q = Σ_b J_bᵀ·w_b + τ − k_d·q̇ − k_p·(q − q_ref) − dt·k_p·q̇`, where
//!    `w_b = (F_b + m_b·g − m_b·a_b, T_b − ω_b × I_b·ω_b − I_b·α_b)` carries the applied force
//!    `F_b` and torque `T_b` about the mass centre and the velocity-product (Coriolis and
//!    centripetal) accelerations `a_b`, `α_b` of the body at `q̈ = 0`; `Q` is summed over the
//!    subtrees in one backward pass, as in recursive Newton–Euler;
//! 3. `v⁺ = v + dt·M̃⁻¹·Q`, then `q⁺ = q + dt·q̇⁺`, the root's mass centre `c⁺ = c + dt·v_c⁺` and
//!    its orientation `R⁺ = exp(dt·ω⁺)·R` (turned about the mass centre), then the forward
//!    kinematics and velocities of every body at the new state ([`Tree::advance`]).
//!
//! Rapier's multibody differs in two ways: it treats the Coriolis and gyroscopic terms
//! semi-implicitly (with an energy guard that falls back to the explicit form), and it builds
//! `M̃` at the end of a step for the next. The conservation tests, the MuJoCo check of a logged
//! walk and the engine comparison test hold both engines to the same physics.

use nalgebra::{DMatrix, Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::config::Engine;
use crate::dynamics::Dynamics;
use crate::error::SimError;
use crate::mechanism::{JointSpec, Mechanism};

/// Why the tree refuses a state ([`Dynamics::begin_step`], and at construction).
const NOT_POSITIVE_DEFINITE: &str = "the joint-space mass matrix is not positive definite";

/// How a body hangs from its parent, as the tree steps it.
#[derive(Debug, Clone, Copy)]
enum Link {
    Root,
    Revolute {
        parent: usize,
        parent_from_joint: Isometry3<f64>,
        axis: Unit<Vector3<f64>>,
        /// Revolute-joint index (body order).
        joint: usize,
    },
    Fixed {
        parent: usize,
        parent_from_joint: Isometry3<f64>,
    },
}

impl Link {
    fn parent(&self) -> Option<usize> {
        match *self {
            Link::Root => None,
            Link::Revolute { parent, .. } | Link::Fixed { parent, .. } => Some(parent),
        }
    }
}

/// The dynamics of one [`Mechanism`]: structure, state, and the buffers of a step (sized at
/// construction; a step allocates nothing).
#[derive(Debug, Clone)]
pub(crate) struct Tree {
    links: Vec<Link>,
    mass: Vec<f64>,
    /// Mass centre in the body frame.
    com: Vec<Vector3<f64>>,
    /// Inertia about the mass centre, body axes.
    inertia: Vec<Matrix3<f64>>,
    free_root: bool,
    /// Generalised velocity dimension.
    n: usize,
    /// Index of the first joint rate in `v` (6 for a free root, else 0).
    off: usize,
    /// The generalised-velocity columns in which body `b`'s Jacobian can be non-zero: the root
    /// dofs, then the revolute joints from the root down to `b` (depends only on the tree).
    cols: Vec<Vec<usize>>,
    /// Body moved by each revolute joint.
    joint_body: Vec<usize>,

    // State.
    root: Isometry3<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    /// Implicit spring stiffness, rest angle and damping per revolute joint.
    kp: Vec<f64>,
    q_ref: Vec<f64>,
    kd: Vec<f64>,
    /// Armature (reflected rotor inertia) per revolute joint, kg m².
    armature: Vec<f64>,

    // Kinematics of the current state.
    pose: Vec<Isometry3<f64>>,
    /// World mass centre.
    c: Vec<Vector3<f64>>,
    /// World inertia about the mass centre.
    iw: Vec<Matrix3<f64>>,
    /// World axis of the body's revolute joint (zero for other bodies).
    axis_w: Vec<Vector3<f64>>,
    /// Mass-centre velocity and angular velocity, world frame.
    lin: Vec<Vector3<f64>>,
    ang: Vec<Vector3<f64>>,

    // Applied loads of the current step.
    force: Vec<Vector3<f64>>,
    torque: Vec<Vector3<f64>>,
    tau: Vec<f64>,

    // More structure (depends only on the tree, listed once).
    /// Strict ancestors of each dof (the root's dofs are a chain 0 → 5), as increasing
    /// contiguous ranges of dof indices (two for a leg dof: the root's and the leg's part above
    /// it), so the factor's loops run on slices.
    anc_ranges: Vec<Vec<std::ops::Range<usize>>>,
    /// `cols[b]` as contiguous ranges.
    path_ranges: Vec<Vec<std::ops::Range<usize>>>,
    /// Body owning each dof (the root for the root's six).
    dof_body: Vec<usize>,
    // Buffers of a step.
    /// Composite (subtree) mass, first moment and rotational inertia about the root's mass
    /// centre, per body.
    cm: Vec<f64>,
    ch: Vec<Vector3<f64>>,
    ci: Vec<Matrix3<f64>>,
    /// Unit twist of each dof, packed (ω, v): angular velocity and velocity of the root's mass
    /// centre point.
    tw: Vec<[f64; 6]>,
    /// Whether body `b` carries contact spheres (only those bodies' Jacobians are kept).
    contact_body: Vec<bool>,
    /// Body Jacobians of the contact bodies, 6 × n (rows: mass-centre velocity, angular
    /// velocity); the columns outside `cols[b]` stay zero.
    jac: Vec<DMatrix<f64>>,
    /// Scratch of [`Dynamics::inverse_inertia`] (6 · contact bodies · n).
    wb_scratch: Vec<f64>,
    /// M̃ and then its factor U (M̃ = U·Uᵀ), stored by columns: `m[j·n + i]` = entry (i, j)
    /// for i an ancestor of j or i = j (M̃'s upper triangle and U's pattern); other entries
    /// are never read.
    m: Vec<f64>,
    factored: bool,
    /// Velocity-product accelerations of each body: angular, mass-centre linear.
    alpha: Vec<Vector3<f64>>,
    acc: Vec<Vector3<f64>>,
    /// Subtree force and moment about the world origin.
    fs: Vec<Vector3<f64>>,
    ns: Vec<Vector3<f64>>,
    /// Generalised force, then acceleration.
    qf: Vec<f64>,
}

impl Tree {
    /// The tree of `mech` with the root at `world_from_root`, revolute angles `q0` (body order)
    /// and zero velocities. The caller has validated `mech` and the length of `q0`.
    pub(crate) fn new(mech: &Mechanism, world_from_root: &Isometry3<f64>, q0: &[f64]) -> Tree {
        let nb = mech.bodies.len();
        let free_root = matches!(mech.bodies[0].joint, JointSpec::Root { fixed: false });
        let off = if free_root { 6 } else { 0 };
        let mut links = Vec::with_capacity(nb);
        let mut joint_body = Vec::new();
        let mut cols: Vec<Vec<usize>> = Vec::with_capacity(nb);
        for (b, spec) in mech.bodies.iter().enumerate() {
            let (link, own) = match &spec.joint {
                JointSpec::Root { .. } => (Link::Root, None),
                JointSpec::Revolute {
                    parent,
                    parent_from_joint,
                    axis,
                } => {
                    let joint = joint_body.len();
                    joint_body.push(b);
                    (
                        Link::Revolute {
                            parent: *parent,
                            parent_from_joint: *parent_from_joint,
                            axis: *axis,
                            joint,
                        },
                        Some(off + joint),
                    )
                }
                JointSpec::Fixed {
                    parent,
                    parent_from_joint,
                } => (
                    Link::Fixed {
                        parent: *parent,
                        parent_from_joint: *parent_from_joint,
                    },
                    None,
                ),
            };
            let mut c = match link.parent() {
                Some(p) => cols[p].clone(),
                None => (0..off).collect(),
            };
            c.extend(own);
            cols.push(c);
            links.push(link);
        }
        let nj = joint_body.len();
        let n = off + nj;
        let z3 = Vector3::zeros();
        let dof_body: Vec<usize> = (0..n)
            .map(|d| if d < off { 0 } else { joint_body[d - off] })
            .collect();
        let anc_ranges = (0..n)
            .map(|d| {
                let anc: Vec<usize> = cols[dof_body[d]]
                    .iter()
                    .copied()
                    .take_while(|&i| i < d)
                    .collect();
                ranges(&anc)
            })
            .collect();
        let path_ranges = cols.iter().map(|c| ranges(c)).collect();
        let mut t = Tree {
            links,
            mass: mech.bodies.iter().map(|b| b.mass).collect(),
            com: mech.bodies.iter().map(|b| b.com).collect(),
            inertia: mech.bodies.iter().map(|b| b.inertia).collect(),
            free_root,
            n,
            off,
            cols,
            joint_body,
            root: *world_from_root,
            q: q0.to_vec(),
            v: vec![0.0; n],
            kp: vec![0.0; nj],
            q_ref: vec![0.0; nj],
            kd: vec![0.0; nj],
            armature: vec![0.0; nj],
            pose: vec![Isometry3::identity(); nb],
            c: vec![z3; nb],
            iw: vec![Matrix3::zeros(); nb],
            axis_w: vec![z3; nb],
            lin: vec![z3; nb],
            ang: vec![z3; nb],
            force: vec![z3; nb],
            torque: vec![z3; nb],
            tau: vec![0.0; nj],
            anc_ranges,
            path_ranges,
            dof_body,
            cm: vec![0.0; nb],
            ch: vec![z3; nb],
            ci: vec![Matrix3::zeros(); nb],
            tw: vec![[0.0; 6]; n],
            contact_body: mech.bodies.iter().map(|b| !b.spheres.is_empty()).collect(),
            jac: vec![DMatrix::zeros(6, n); nb],
            wb_scratch: vec![
                0.0;
                6 * mech.bodies.iter().filter(|b| !b.spheres.is_empty()).count() * n
            ],
            m: vec![0.0; n * n],
            factored: false,
            alpha: vec![z3; nb],
            acc: vec![z3; nb],
            fs: vec![z3; nb],
            ns: vec![z3; nb],
            qf: vec![0.0; n],
        };
        t.kinematics();
        t
    }

    /// The tree of `mech` for a world stepping at `dt` ([`Tree::new`]), refused at once if its
    /// mass matrix is not positive definite at the start.
    pub(crate) fn for_world(
        mech: &Mechanism,
        dt: f64,
        world_from_root: &Isometry3<f64>,
        q0: &[f64],
    ) -> Result<Tree, SimError> {
        let mut t = Tree::new(mech, world_from_root, q0);
        if !t.prepare(dt) {
            return Err(SimError::Mechanism {
                body: 0,
                message: NOT_POSITIVE_DEFINITE.into(),
            });
        }
        Ok(t)
    }

    /// Angle of revolute joint `k`, rad.
    pub(crate) fn q(&self, k: usize) -> f64 {
        self.q[k]
    }

    /// Rate of revolute joint `k`, rad/s.
    pub(crate) fn qd(&self, k: usize) -> f64 {
        self.v[self.off + k]
    }

    /// World axis of revolute joint `k`.
    pub(crate) fn joint_axis(&self, k: usize) -> Vector3<f64> {
        self.axis_w[self.joint_body[k]]
    }

    /// `world_from_body` of body `b`.
    pub(crate) fn body_pose(&self, b: usize) -> &Isometry3<f64> {
        &self.pose[b]
    }

    /// World mass centre of body `b`.
    pub(crate) fn body_com(&self, b: usize) -> Vector3<f64> {
        self.c[b]
    }

    /// Mass-centre velocity and angular velocity of body `b`, world frame.
    pub(crate) fn body_velocity(&self, b: usize) -> (Vector3<f64>, Vector3<f64>) {
        (self.lin[b], self.ang[b])
    }

    /// Velocity of the point `p` (world) moving with body `b`.
    pub(crate) fn velocity_at_point(&self, b: usize, p: &Vector3<f64>) -> Vector3<f64> {
        self.lin[b] + self.ang[b].cross(&(p - self.c[b]))
    }

    /// Sets the root's mass-centre and angular velocity (ignored for a welded root) and the
    /// joint rates; the bodies' velocities follow at once.
    pub(crate) fn set_velocities(&mut self, lin: &Vector3<f64>, ang: &Vector3<f64>, qd: &[f64]) {
        if self.free_root {
            for r in 0..3 {
                self.v[r] = lin[r];
                self.v[3 + r] = ang[r];
            }
        }
        self.v[self.off..].copy_from_slice(qd);
        self.kinematics();
    }

    /// Sets the implicit spring and damper of revolute joint `k`.
    pub(crate) fn set_joint_spring(&mut self, k: usize, kp: f64, q_ref: f64, kd: f64) {
        self.kp[k] = kp;
        self.q_ref[k] = q_ref;
        self.kd[k] = kd;
    }

    /// Sets the armature (reflected rotor inertia) of revolute joint `k`, kg m².
    pub(crate) fn set_armature(&mut self, k: usize, a: f64) {
        self.armature[k] = a;
    }

    /// Clears the applied loads and builds and factorises M̃ at the current state (step 1).
    /// Returns `false` if M̃ is not positive definite.
    pub(crate) fn prepare(&mut self, dt: f64) -> bool {
        self.force.fill(Vector3::zeros());
        self.torque.fill(Vector3::zeros());
        self.tau.fill(0.0);
        let n = self.n;
        let nb = self.links.len();
        // Composite rigid bodies (Featherstone's CRBA), about the root's mass centre r0 (not
        // the world origin, so that no large lever arms cancel): the mass, first moment and
        // rotational inertia of every subtree, summed leaves to root.
        let r0 = self.c[0];
        for b in 0..nb {
            let m = self.mass[b];
            let d = self.c[b] - r0;
            self.cm[b] = m;
            self.ch[b] = d * m;
            self.ci[b] =
                self.iw[b] + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
        }
        for b in (1..nb).rev() {
            let p = self.links[b].parent().unwrap_or(0);
            let (m, h, i) = (self.cm[b], self.ch[b], self.ci[b]);
            self.cm[p] += m;
            self.ch[p] += h;
            self.ci[p] += i;
        }
        // The unit twist of every dof: angular velocity and the velocity of the point r0.
        for d in 0..n {
            let (w, v) = if d < self.off {
                let e = Vector3::ith(d % 3, 1.0);
                if d < 3 {
                    (Vector3::zeros(), e)
                } else {
                    (e, Vector3::zeros())
                }
            } else {
                let jb = self.joint_body[d - self.off];
                let a = self.axis_w[jb];
                (a, a.cross(&(r0 - self.pose[jb].translation.vector)))
            };
            let t = &mut self.tw[d];
            t[..3].copy_from_slice(w.as_slice());
            t[3..].copy_from_slice(v.as_slice());
        }
        // M[i][j] = s_iᵀ·I_c(j)·s_j for dof i on the path from the root to dof j (upper
        // triangle; M is zero elsewhere): the composite of j's body moving with j's unit twist
        // has momentum P = m·v + ω × h, angular momentum about r0 L = I·ω + h × v, and dof i
        // feels L·ω_i + P·v_i.
        for d in 0..n {
            let b = self.dof_body[d];
            let (m, h, ci) = (self.cm[b], self.ch[b], self.ci[b]);
            let (w, v) = twist(&self.tw[d]);
            let p = v * m + w.cross(&h);
            let l = ci * w + h.cross(&v);
            let f = [l.x, l.y, l.z, p.x, p.y, p.z];
            let md = &mut self.m[d * n..d * n + n];
            for r in &self.anc_ranges[d] {
                for (x, t) in md[r.clone()].iter_mut().zip(&self.tw[r.clone()]) {
                    *x = dot6(&f, t);
                }
            }
            md[d] = dot6(&f, &self.tw[d]);
        }
        // The Jacobians of the contact bodies (mass-centre velocity, angular velocity).
        for b in 0..nb {
            if !self.contact_body[b] {
                continue;
            }
            let cb = self.c[b];
            let js = self.jac[b].as_mut_slice();
            for &d in &self.cols[b] {
                let (w, v) = twist(&self.tw[d]);
                // Velocity of the point c_b: v(r0) + ω × (c_b − r0).
                let lin = v + w.cross(&(cb - r0));
                let c = &mut js[6 * d..6 * d + 6];
                c[..3].copy_from_slice(lin.as_slice());
                c[3..].copy_from_slice(w.as_slice());
            }
        }
        for k in 0..self.kp.len() {
            let d = (self.off + k) * (n + 1);
            self.m[d] += self.armature[k] + dt * self.kd[k] + dt * dt * self.kp[k];
        }
        self.factored = self.factor();
        self.factored
    }

    /// The body-space inverse inertia W = J·M̃⁻¹·Jᵀ of `bodies` (6 rows each: mass-centre
    /// velocity, angular velocity) into `wb` (6·len × 6·len), as Yᵀ·Y with Y = U⁻¹·Jᵀ
    /// (M̃ = U·Uᵀ, [`Tree::factor`]). A Jacobian column of body b is non-zero only on b's path
    /// from the root (`cols[b]`), and so is its column of Y (U has the tree's sparsity), so the
    /// substitution runs on that path and the product of two columns on the paths' common
    /// part. `y` is scratch of at least 6·len·n. Returns `false` without a factor of this
    /// state.
    pub(crate) fn inverse_inertia(
        &self,
        bodies: &[usize],
        y: &mut [f64],
        wb: &mut nalgebra::DMatrixViewMut<'_, f64>,
    ) -> bool {
        let n = self.n;
        let m = 6 * bodies.len();
        if !self.factored || y.len() < m * n || wb.nrows() != m || wb.ncols() != m {
            return false;
        }
        // Y of body k: n rows of 6 (row d: the six Jacobian columns' entries at dof d, which
        // is how the column-major 6 × n Jacobian lies in memory), so every operation below
        // works on six columns at once.
        for (k, &b) in bodies.iter().enumerate() {
            let jac = self.jac[b].as_slice();
            let yk = &mut y[6 * n * k..6 * n * (k + 1)];
            for r in &self.path_ranges[b] {
                yk[6 * r.start..6 * r.end].copy_from_slice(&jac[6 * r.start..6 * r.end]);
            }
            for &j in self.cols[b].iter().rev() {
                let uj = &self.m[j * n..j * n + n];
                let inv = 1.0 / uj[j];
                let mut z = [0.0; 6];
                for (zr, yr) in z.iter_mut().zip(&mut yk[6 * j..6 * j + 6]) {
                    *yr *= inv;
                    *zr = *yr;
                }
                for r in &self.anc_ranges[j] {
                    for (yi, &u) in yk[6 * r.start..6 * r.end]
                        .chunks_exact_mut(6)
                        .zip(&uj[r.clone()])
                    {
                        for (a, zr) in yi.iter_mut().zip(&z) {
                            *a -= u * zr;
                        }
                    }
                }
            }
        }
        // W(k1, k2) = Σ_d Y_k1[d]ᵀ·Y_k2[d] over the dofs on both bodies' paths (a common
        // prefix of the two root-first paths; Y is zero elsewhere).
        for (k1, &b1) in bodies.iter().enumerate() {
            for (k2, &b2) in bodies.iter().enumerate().skip(k1) {
                let (p1, p2) = (&self.cols[b1], &self.cols[b2]);
                let mut left = p1.iter().zip(p2).take_while(|(a, b)| a == b).count();
                let mut w = [[0.0; 6]; 6];
                for r in &self.path_ranges[b1] {
                    if left == 0 {
                        break;
                    }
                    let end = r.end.min(r.start + left);
                    left -= end - r.start;
                    let y1 = &y[6 * n * k1 + 6 * r.start..6 * n * k1 + 6 * end];
                    let y2 = &y[6 * n * k2 + 6 * r.start..6 * n * k2 + 6 * end];
                    for (a, c) in y1.chunks_exact(6).zip(y2.chunks_exact(6)) {
                        for (wr, &ar) in w.iter_mut().zip(a) {
                            for (x, &cr) in wr.iter_mut().zip(c) {
                                *x += ar * cr;
                            }
                        }
                    }
                }
                for (r1, wr) in w.iter().enumerate() {
                    for (r2, &x) in wr.iter().enumerate() {
                        wb[(6 * k1 + r1, 6 * k2 + r2)] = x;
                        wb[(6 * k2 + r2, 6 * k1 + r1)] = x;
                    }
                }
            }
        }
        true
    }

    /// Factorises M̃ = U·Uᵀ in place, U upper triangular, eliminating from the last dof (a
    /// leaf) to the first (the root): U[i][j] is non-zero only where M̃'s upper triangle is,
    /// i an ancestor of j or j itself, so there is no fill-in and the work is Σ_j |anc(j)|²/2
    /// (the order of Featherstone's LTL and of MuJoCo's `mj_factorM`). Reads and writes only
    /// those entries. Returns `false` if M̃ is not positive definite.
    fn factor(&mut self) -> bool {
        let n = self.n;
        for j in (0..n).rev() {
            let d = self.m[j * n + j];
            if d.is_nan() || d <= 0.0 {
                return false;
            }
            let d = d.sqrt();
            self.m[j * n + j] = d;
            for r in &self.anc_ranges[j] {
                for x in &mut self.m[j * n + r.start..j * n + r.end] {
                    *x /= d;
                }
            }
            // Column i of the ancestor block loses U[k][j]·U[i][j] for k ≤ i, k ancestor of j
            // (column i lies before column j in memory: i < j).
            let (head, tail) = self.m.split_at_mut(j * n);
            let uj = &tail[..n];
            for i in self.anc_ranges[j].iter().flat_map(|r| r.clone()) {
                let uij = uj[i];
                let ui = &mut head[i * n..i * n + n];
                for r in &self.anc_ranges[j] {
                    let end = r.end.min(i + 1);
                    if r.start < end {
                        axpy(&mut ui[r.start..end], -uij, &uj[r.start..end]);
                    }
                }
            }
        }
        true
    }

    /// Solves M̃·x = b in place with the factor of [`Tree::factor`]: U·z = b from the last
    /// dof up, then Uᵀ·x = z from the first down.
    fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        for j in (0..n).rev() {
            let uj = &self.m[j * n..j * n + n];
            let z = b[j] / uj[j];
            b[j] = z;
            for r in &self.anc_ranges[j] {
                axpy(&mut b[r.clone()], -z, &uj[r.clone()]);
            }
        }
        for j in 0..n {
            let uj = &self.m[j * n..j * n + n];
            let s: f64 = self.anc_ranges[j]
                .iter()
                .map(|r| dot(&uj[r.clone()], &b[r.clone()]))
                .sum();
            b[j] = (b[j] - s) / uj[j];
        }
    }

    /// Adds the force `f` acting at the world point `p` of body `b`.
    pub(crate) fn add_force_at_point(&mut self, b: usize, f: &Vector3<f64>, p: &Vector3<f64>) {
        self.force[b] += f;
        self.torque[b] += (p - self.c[b]).cross(f);
    }

    /// Adds the torque `t` of revolute joint `k` (on its child, and −t on its parent).
    pub(crate) fn add_joint_torque(&mut self, k: usize, t: f64) {
        self.tau[k] += t;
    }

    /// Steps 2 and 3: the generalised force, the velocity update, the position update and the
    /// kinematics of the new state. [`Tree::prepare`] must have succeeded at this state.
    pub(crate) fn advance(&mut self, dt: f64, gravity: &Vector3<f64>) {
        let nb = self.links.len();
        // Velocity-product accelerations, root to leaves.
        self.alpha[0] = Vector3::zeros();
        self.acc[0] = Vector3::zeros();
        for b in 1..nb {
            let p = self.links[b].parent().unwrap_or(0);
            let wp = self.ang[p];
            let wb = self.ang[b];
            let o = self.pose[b].translation.vector;
            let r_po = o - self.c[p];
            let r_ob = self.c[b] - o;
            let alpha = self.alpha[p] + wp.cross(&(wb - wp));
            self.acc[b] = self.acc[p]
                + self.alpha[p].cross(&r_po)
                + wp.cross(&wp.cross(&r_po))
                + alpha.cross(&r_ob)
                + wb.cross(&wb.cross(&r_ob));
            self.alpha[b] = alpha;
        }
        // Body wrenches, then subtree sums about the world origin, leaves to root.
        for b in 0..nb {
            let m = self.mass[b];
            let iw = self.iw[b];
            let w = self.ang[b];
            let f = self.force[b] + m * (gravity - self.acc[b]);
            let t = self.torque[b] - w.cross(&(iw * w)) - iw * self.alpha[b];
            self.fs[b] = f;
            self.ns[b] = self.c[b].cross(&f) + t;
        }
        for b in (1..nb).rev() {
            let p = self.links[b].parent().unwrap_or(0);
            let (f, n) = (self.fs[b], self.ns[b]);
            self.fs[p] += f;
            self.ns[p] += n;
        }
        if self.free_root {
            let (f, n) = (self.fs[0], self.ns[0]);
            let n0 = n - self.c[0].cross(&f);
            for r in 0..3 {
                self.qf[r] = f[r];
                self.qf[3 + r] = n0[r];
            }
        }
        for (k, &b) in self.joint_body.iter().enumerate() {
            let o = self.pose[b].translation.vector;
            let moment = self.ns[b] - o.cross(&self.fs[b]);
            let qd = self.v[self.off + k];
            self.qf[self.off + k] = self.axis_w[b].dot(&moment) + self.tau[k]
                - self.kd[k] * qd
                - self.kp[k] * (self.q[k] - self.q_ref[k])
                - dt * self.kp[k] * qd;
        }
        let mut qf = std::mem::take(&mut self.qf);
        self.solve(&mut qf);
        self.qf = qf;
        for (v, a) in self.v.iter_mut().zip(&self.qf) {
            *v += dt * a;
        }
        for (k, q) in self.q.iter_mut().enumerate() {
            *q += dt * self.v[self.off + k];
        }
        if self.free_root {
            let vc = Vector3::new(self.v[0], self.v[1], self.v[2]);
            let w = Vector3::new(self.v[3], self.v[4], self.v[5]);
            let c = self.c[0] + dt * vc;
            let mut rot = UnitQuaternion::from_scaled_axis(w * dt) * self.root.rotation;
            rot.renormalize();
            self.root = Isometry3::from_parts(Translation3::from(c - rot * self.com[0]), rot);
        }
        self.factored = false;
        self.kinematics();
    }

    /// Poses, mass centres, world inertias, axes and velocities of every body at the current
    /// coordinates and velocities.
    fn kinematics(&mut self) {
        for b in 0..self.links.len() {
            let (pose, parent, rate) = match self.links[b] {
                Link::Root => (self.root, None, 0.0),
                Link::Revolute {
                    parent,
                    parent_from_joint,
                    axis,
                    joint,
                } => {
                    let pose = self.pose[parent]
                        * parent_from_joint
                        * UnitQuaternion::from_axis_angle(&axis, self.q[joint]);
                    self.axis_w[b] = pose.rotation * axis.into_inner();
                    (pose, Some(parent), self.v[self.off + joint])
                }
                Link::Fixed {
                    parent,
                    parent_from_joint,
                } => (self.pose[parent] * parent_from_joint, Some(parent), 0.0),
            };
            self.pose[b] = pose;
            self.c[b] = (pose * nalgebra::Point3::from(self.com[b])).coords;
            let r = pose.rotation.to_rotation_matrix();
            self.iw[b] = r.matrix() * self.inertia[b] * r.matrix().transpose();
            match parent {
                None => {
                    if self.free_root {
                        self.lin[0] = Vector3::new(self.v[0], self.v[1], self.v[2]);
                        self.ang[0] = Vector3::new(self.v[3], self.v[4], self.v[5]);
                    }
                }
                Some(p) => {
                    let o = pose.translation.vector;
                    let wp = self.ang[p];
                    let wb = wp + self.axis_w[b] * rate;
                    self.lin[b] =
                        self.lin[p] + wp.cross(&(o - self.c[p])) + wb.cross(&(self.c[b] - o));
                    self.ang[b] = wb;
                }
            }
        }
    }
}

/// `idx` (increasing) as contiguous ranges.
fn ranges(idx: &[usize]) -> Vec<std::ops::Range<usize>> {
    let mut out: Vec<std::ops::Range<usize>> = Vec::new();
    for &i in idx {
        match out.last_mut() {
            Some(r) if r.end == i => r.end = i + 1,
            _ => out.push(i..i + 1),
        }
    }
    out
}

/// y += a·x.
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

/// The angular and the linear part of a packed twist.
fn twist(t: &[f64; 6]) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::new(t[0], t[1], t[2]),
        Vector3::new(t[3], t[4], t[5]),
    )
}

/// x·y of 6-vectors.
fn dot6(x: &[f64; 6], y: &[f64; 6]) -> f64 {
    x[0] * y[0] + x[1] * y[1] + x[2] * y[2] + x[3] * y[3] + x[4] * y[4] + x[5] * y[5]
}

/// x·y.
fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

impl Dynamics for Tree {
    fn engine(&self) -> Engine {
        Engine::Tree
    }

    fn ndofs(&self) -> usize {
        self.n
    }

    fn q(&self, k: usize) -> f64 {
        Tree::q(self, k)
    }

    fn qd(&self, k: usize) -> f64 {
        Tree::qd(self, k)
    }

    fn joint_axis(&self, k: usize) -> Vector3<f64> {
        Tree::joint_axis(self, k)
    }

    fn body_pose(&self, b: usize) -> Isometry3<f64> {
        *Tree::body_pose(self, b)
    }

    fn body_com(&self, b: usize) -> Vector3<f64> {
        Tree::body_com(self, b)
    }

    fn body_velocity(&self, b: usize) -> (Vector3<f64>, Vector3<f64>) {
        Tree::body_velocity(self, b)
    }

    fn velocity_at_point(&self, b: usize, p: &Vector3<f64>) -> Vector3<f64> {
        Tree::velocity_at_point(self, b, p)
    }

    /// Only a lone free body is standalone here.
    fn set_body_velocity(&mut self, b: usize, lin: &Vector3<f64>, ang: &Vector3<f64>) -> bool {
        if b != 0 || self.links.len() != 1 || !self.free_root {
            return false;
        }
        Tree::set_velocities(self, lin, ang, &[]);
        true
    }

    /// The bodies' velocities follow at once.
    fn set_velocities(&mut self, lin: &Vector3<f64>, ang: &Vector3<f64>, qd: &[f64]) -> bool {
        if self.joint_body.is_empty() {
            return false;
        }
        Tree::set_velocities(self, lin, ang, qd);
        true
    }

    fn set_joint_spring(&mut self, k: usize, kp: f64, q_ref: f64, kd: f64) {
        Tree::set_joint_spring(self, k, kp, q_ref, kd);
    }

    fn set_joint_armature(&mut self, k: usize, a: f64) {
        self.set_armature(k, a);
    }

    /// Builds and factorises M̃ and the Jacobians at the start-of-step state ([`Tree::prepare`]).
    fn begin_step(&mut self, dt: f64) -> Result<(), &'static str> {
        if self.prepare(dt) {
            Ok(())
        } else {
            Err(NOT_POSITIVE_DEFINITE)
        }
    }

    /// From the step's factor of M̃ ([`Tree::inverse_inertia`]).
    fn inverse_inertia(
        &mut self,
        bodies: &[usize],
        wb: &mut nalgebra::DMatrixViewMut<'_, f64>,
    ) -> bool {
        if self.n == 0 {
            return true;
        }
        let mut y = std::mem::take(&mut self.wb_scratch);
        let ok = Tree::inverse_inertia(self, bodies, &mut y, wb);
        self.wb_scratch = y;
        ok
    }

    fn add_force_at_point(&mut self, b: usize, f: &Vector3<f64>, p: &Vector3<f64>) {
        Tree::add_force_at_point(self, b, f, p);
    }

    fn add_joint_torques(&mut self, tau: &[f64]) {
        for (k, &t) in tau.iter().enumerate() {
            self.add_joint_torque(k, t);
        }
    }

    fn advance(&mut self, dt: f64, gravity: &Vector3<f64>) {
        Tree::advance(self, dt, gravity);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::RobotModel;

    /// The composite-rigid-body M equals the kinetic-energy metric of the tree's own velocity
    /// recursion, entry by entry: vᵀ·M·v = Σ_b m_b·|v_b|² + ω_bᵀ·I_b·ω_b for v = e_i and
    /// v = e_i + e_j (polarisation), on the biped in a skewed posture far from the origin.
    #[test]
    fn mass_matrix_is_the_kinetic_energy_metric_of_the_velocity_recursion() {
        let model = RobotModel::default_biped();
        let mech = Mechanism::from_model(&model, false);
        let nq = mech.revolute_bodies().len();
        let q0: Vec<f64> = (0..nq).map(|k| 0.5 * ((k as f64) * 1.9).sin()).collect();
        let root = Isometry3::from_parts(
            Translation3::new(4.0, -1.5, 0.9),
            UnitQuaternion::from_euler_angles(0.2, -0.3, 1.1),
        );
        let mut t = Tree::new(&mech, &root, &q0);
        assert!(t.prepare(0.0));
        let n = t.ndofs();
        // M = U·Uᵀ from the factor (U on the tree's pattern: i an ancestor of j, or i = j).
        let u = DMatrix::from_fn(n, n, |i, j| {
            if i == j || t.anc_ranges[j].iter().any(|r| r.contains(&i)) {
                t.m[j * n + i]
            } else {
                0.0
            }
        });
        let m = &u * u.transpose();
        let two_ke = |t: &mut Tree, v: &[f64]| -> f64 {
            let lin = Vector3::new(v[0], v[1], v[2]);
            let ang = Vector3::new(v[3], v[4], v[5]);
            t.set_velocities(&lin, &ang, &v[6..]);
            (0..t.links.len())
                .map(|b| {
                    let (vc, w) = t.body_velocity(b);
                    t.mass[b] * vc.norm_squared() + w.dot(&(t.iw[b] * w))
                })
                .sum()
        };
        let scale = m.amax();
        let mut worst = 0.0f64;
        let mut v = vec![0.0; n];
        for i in 0..n {
            v.fill(0.0);
            v[i] = 1.0;
            let kii = two_ke(&mut t, &v);
            worst = worst.max((kii - m[(i, i)]).abs());
            for j in i + 1..n {
                v.fill(0.0);
                v[j] = 1.0;
                let kjj = two_ke(&mut t, &v);
                v[i] = 1.0;
                let kij = (two_ke(&mut t, &v) - kii - kjj) / 2.0;
                worst = worst.max((kij - m[(i, j)]).abs());
            }
        }
        println!(
            "M from CRBA vs the kinetic energy: largest difference {:.2e} of max|M| {scale:.3}",
            worst / scale
        );
        assert!(worst <= 1e-12 * scale, "{worst:e} of {scale}");

        // The sparse solve inverts M, and W = J·M⁻¹·Jᵀ of both feet equals the dense product.
        let b: Vec<f64> = (0..n).map(|k| ((k * 7) as f64 * 0.31).cos()).collect();
        let mut x = b.clone();
        t.solve(&mut x);
        let r = &m * DMatrix::from_column_slice(n, 1, &x) - DMatrix::from_column_slice(n, 1, &b);
        assert!(r.amax() <= 1e-12 * scale, "solve residual {:e}", r.amax());
        let feet: Vec<usize> = model.feet.to_vec();
        let mut y = vec![0.0; 12 * n];
        let mut wb = DMatrix::<f64>::zeros(12, 12);
        assert!(t.inverse_inertia(&feet, &mut y, &mut wb.view_mut((0, 0), (12, 12))));
        let mut jac = DMatrix::<f64>::zeros(12, n);
        for (k, &f) in feet.iter().enumerate() {
            jac.view_mut((6 * k, 0), (6, n)).copy_from(&t.jac[f]);
        }
        // J·v is the feet's velocity from the velocity recursion.
        let v: Vec<f64> = (0..n).map(|k| ((k * 3) as f64 * 0.77).sin()).collect();
        t.set_velocities(
            &Vector3::new(v[0], v[1], v[2]),
            &Vector3::new(v[3], v[4], v[5]),
            &v[6..],
        );
        let jv = &jac * DMatrix::from_column_slice(n, 1, &v);
        for (k, &f) in feet.iter().enumerate() {
            let (vc, w) = t.body_velocity(f);
            for r in 0..3 {
                assert!((jv[6 * k + r] - vc[r]).abs() < 1e-12, "{jv} {vc}");
                assert!((jv[6 * k + 3 + r] - w[r]).abs() < 1e-12, "{jv} {w}");
            }
        }
        let dense = &jac * m.clone().cholesky().unwrap().solve(&jac.transpose());
        let err = (&wb - &dense).amax() / dense.amax();
        println!("W of both feet vs the dense J·M⁻¹·Jᵀ: {err:.2e} of its largest entry");
        assert!(err <= 1e-12, "{err:e}");
    }
}
