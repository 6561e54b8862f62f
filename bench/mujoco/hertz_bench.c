// MuJoCo reference for gaitlab's simulation step: the shipped biped, an explicit joint PD servo
// following a joint trajectory from a CSV file, and ground contact either by the paper's Hertz law
// (App. C eq. 20, corrected in ERRATA item 3) applied natively in an `mjcb_passive` callback, or by
// MuJoCo's own soft contacts (for context), or no ground at all (`none`, to split the cost).
//
// Timing: thread CPU time (CLOCK_THREAD_CPUTIME_ID) around the step loop only (servo + mj_step);
// model loading, the initial posture and all diagnostics are outside it. Each timed run starts from
// the same initial state; after the timed runs one untimed run records the sanity numbers.
//
// Output: one JSON object on stdout. Built and run by bench/mujoco/run_mujoco.py.

#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mujoco/mujoco.h>

#define NJ 12
#define MAX_SPHERES 64
#define MAX_ROWS 2000000

static const char* JOINT_NAMES[NJ] = {
    "l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ankle_pitch", "l_ankle_roll",
    "r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll"};

// ---------------------------------------------------------------------------------------------
// Hertz ground law (the callback reads these globals: mjcb_passive has no user pointer)
//
// Normal: F_n = K delta^1.5 [1 + k s(v_p)], K = 0.733 E sqrt(R), k = (1 - Cr^2)/(1 + Cr^2),
// s = tanh(2.5 v_p / v_t) for |v_p| < v_t and +-0.99 at and beyond (ERRATA 3), v_p = penetration
// rate (> 0 while compressing). Never negative.
// Friction, one of
//   tanh:    F_t = -mu F_n tanh(|v_s| / v_f) v_s/|v_s|   (regularised Coulomb, no stiction)
//   bristle: F_t = -k_b z - c_b v_s with z the tangential displacement of the contact point from an
//            anchor set where the sphere touched down; clipped at mu F_n, the anchor then dragged
//            so the spring alone carries the sliding force (the model of crates/sim/src/contact.rs).
// Optionally (--implicit linear|newton) the damping forces (normal bracket part and, for bristle,
// c_b) are evaluated at the end-of-step velocity they produce, through W = J M^-1 J^T over the
// spheres in contact: backward Euler for the damping, as crates/sim/src/world.rs does (see
// implicit_damping below).
// The force acts at the ground point under the sphere centre, on the foot's material point there.

enum { FRICTION_TANH = 0, FRICTION_BRISTLE = 1 };
enum { IMPLICIT_OFF = 0, IMPLICIT_LINEAR = 1, IMPLICIT_NEWTON = 2 };

typedef struct {
  double E, R, Cr, vt, mu, vf;  // Pa, m, -, m/s, -, m/s
  double kb, cb;                // bristle stiffness N/m, damping N s/m (per sphere)
  int friction, implicit;
  double kn;                    // 0.733 E sqrt(R)
  double k;                     // (1 - Cr^2) / (1 + Cr^2)
} Law;

typedef struct {
  int body;
  double local[3];  // centre in the body frame
  double radius;    // geometric radius (the penetration is radius - centre height)
} Sphere;

typedef struct {  // per sphere in contact, this step
  int sph;
  double p[3], v[3];
  double elastic, spring_t[3], damp[3], D[9];
} Pre;

static Law g_law;
static Sphere g_sph[MAX_SPHERES];
static int g_nsph = 0;
static double* g_jac = NULL;   // (3 MAX_SPHERES) x nv point Jacobians of the spheres in contact
static double* g_minv = NULL;  // D^-1/2 L^-T J^T rows, same size
static double* g_sqrtinvd = NULL;  // nv
static double g_W[3 * MAX_SPHERES * 3 * MAX_SPHERES], g_A[3 * MAX_SPHERES * 3 * MAX_SPHERES];
static double g_b[3 * MAX_SPHERES], g_s[3 * MAX_SPHERES], g_fe[3 * MAX_SPHERES], g_u[3 * MAX_SPHERES];
static double g_z[3 * MAX_SPHERES], g_f[3 * MAX_SPHERES], g_ft[3 * MAX_SPHERES], g_r[3 * MAX_SPHERES];
static long g_solves = 0, g_newton = 0;
static int g_warm = 0;  // --warm-start: Newton starts from the previous step's damping forces
static double g_prev_f[MAX_SPHERES][3];
static int g_prev_valid[MAX_SPHERES];
static int g_start_static = 1;  // start at the static penetration (else: just touching)  // implicit solves and Newton iterations (or linear solves)
static Pre g_pre[MAX_SPHERES];
static double g_anchor[MAX_SPHERES][3];
static int g_has_anchor[MAX_SPHERES];
static long g_calls = 0;
static double g_fn[MAX_SPHERES], g_delta[MAX_SPHERES];
static long g_sliding = 0;

static void contact_reset(void) {
  memset(g_has_anchor, 0, sizeof(g_has_anchor));
  g_calls = 0;
  g_sliding = 0;
  g_solves = 0;
  g_newton = 0;
  memset(g_prev_valid, 0, sizeof(g_prev_valid));
}

// Damping force of one sphere in contact at point velocity u (normal bracket part + bristle
// damping; tanh friction is not part of it) and its diagonal derivative -C (flat ground).
static void damping_at(const Pre* pr, const double u[3], double g[3], double c[3]) {
  const Law* L = &g_law;
  const double vp = -u[2];
  double sg, dsg;
  if (fabs(vp) < L->vt) {
    sg = tanh(2.5 * vp / L->vt);
    dsg = 2.5 / L->vt * (1.0 - sg * sg);
  } else {
    sg = vp > 0 ? 0.99 : -0.99;
    dsg = 0.0;
  }
  const double cb = L->friction == FRICTION_BRISTLE ? L->cb : 0.0;
  g[0] = -cb * u[0];
  g[1] = -cb * u[1];
  g[2] = pr->elastic * L->k * sg;
  c[0] = cb;
  c[1] = cb;
  c[2] = pr->elastic * L->k * dsg;  // d g_z / d u_z = -slope, so C_zz = slope
}

// Solves (I + dt C W) x = b for diagonal C = S^2 >= 0 and symmetric W (n x n) by Woodbury:
// x = b - dt S (I + dt S W S)^-1 S W b, a Cholesky solve. Returns 0 if the factorisation fails.
static int solve_ic_w(int n, const double* W, const double* s, double dt, const double* b, double* x) {
  for (int r = 0; r < n; r++) {
    double acc = 0.0;
    for (int cc = 0; cc < n; cc++) {
      acc += W[r * n + cc] * b[cc];
      g_A[r * n + cc] = (r == cc ? 1.0 : 0.0) + dt * s[r] * W[r * n + cc] * s[cc];
    }
    g_u[r] = s[r] * acc;
  }
  if (mju_cholFactor(g_A, n, 0.0) != n) return 0;
  mju_cholSolve(g_z, g_A, g_u, n);
  for (int r = 0; r < n; r++) x[r] = b[r] - dt * s[r] * g_z[r];
  return 1;
}

// |R|^2 of R(f) = f - g(v + dt W f); also S = sqrt(C(u)) for the Newton matrix I + dt C W.
static double residual(int na, const double* W, double dt, const double* f, double* r, double* s) {
  const int n = 3 * na;
  double norm = 0.0;
  for (int a = 0; a < na; a++) {
    double u[3], g[3], c[3];
    for (int k = 0; k < 3; k++) {
      const double* wr = W + (3 * a + k) * n;
      double acc = 0.0;
      for (int cc = 0; cc < n; cc++) acc += wr[cc] * f[cc];
      u[k] = g_pre[a].v[k] + dt * acc;
    }
    damping_at(&g_pre[a], u, g, c);
    for (int k = 0; k < 3; k++) {
      r[3 * a + k] = f[3 * a + k] - g[k];
      norm += r[3 * a + k] * r[3 * a + k];
      if (s) s[3 * a + k] = c[k] > 0.0 ? sqrt(c[k]) : 0.0;
    }
  }
  return norm;
}

// Semi-implicit damping in contact space, W = J M^-1 J^T over the na spheres in contact:
//   linear: (I - dt D W) f = f_e, D = dg/dv at the current velocity (one linear solve);
//   newton: f = g(v + dt W f) solved by Newton with a backtracking line search on |R|^2
//           (at most 12 iterations and 12 halvings, stop at |R| <= 1e-7 (1 + max|f|)), the
//           scheme of crates/sim/src/world.rs.
static void implicit_damping(const mjModel* m, mjData* d, int na) {
  const int nv = (int)m->nv, n = 3 * na;
  const double dt = m->opt.timestep;
  // W = X^T X with the rows of X = D^-1/2 L^-T J^T (MuJoCo's half solve, M = L^T D L)
  for (int j = 0; j < nv; j++) g_sqrtinvd[j] = sqrt(d->qLDiagInv[j]);
  mj_solveM2(m, d, g_minv, g_jac, g_sqrtinvd, n);
  for (int r = 0; r < n; r++)  // W is symmetric: compute one triangle
    for (int cc = r; cc < n; cc++) {
      double acc = 0.0;
      const double* xr = g_minv + r * nv;
      const double* xc = g_minv + cc * nv;
      for (int j = 0; j < nv; j++) acc += xr[j] * xc[j];
      g_W[r * n + cc] = g_W[cc * n + r] = acc;
    }
  g_solves++;
  if (g_law.implicit == IMPLICIT_LINEAR) {
    for (int a = 0; a < na; a++)
      for (int k = 0; k < 3; k++) {
        const double c = -g_pre[a].D[4 * k];
        g_s[3 * a + k] = c > 0.0 ? sqrt(c) : 0.0;
        g_fe[3 * a + k] = g_pre[a].damp[k];
      }
    g_newton++;
    if (solve_ic_w(n, g_W, g_s, dt, g_fe, g_b))
      for (int a = 0; a < na; a++)
        for (int k = 0; k < 3; k++) g_pre[a].damp[k] = g_b[3 * a + k];
    return;
  }
  // Newton, started from the explicit force g(v) (crates/sim), or with --warm-start from the
  // previous step's solution for spheres that were in contact then
  for (int a = 0; a < na; a++)
    for (int k = 0; k < 3; k++) {
      const int i = g_pre[a].sph;
      g_f[3 * a + k] = (g_warm && g_prev_valid[i]) ? g_prev_f[i][k] : g_pre[a].damp[k];
    }
  double norm = residual(na, g_W, dt, g_f, g_r, g_s);
  for (int it = 0; it < 12; it++) {
    g_newton++;
    double fmax = 0.0;
    for (int k = 0; k < n; k++) fmax = fmax > fabs(g_f[k]) ? fmax : fabs(g_f[k]);
    if (sqrt(norm) <= 1e-7 * (1.0 + fmax)) break;
    for (int k = 0; k < n; k++) g_fe[k] = -g_r[k];
    if (!solve_ic_w(n, g_W, g_s, dt, g_fe, g_b)) break;
    double step = 1.0;
    int accepted = 0;
    for (int h = 0; h < 12; h++) {
      for (int k = 0; k < n; k++) g_ft[k] = g_f[k] + step * g_b[k];
      const double trial = residual(na, g_W, dt, g_ft, g_r, NULL);
      if (trial < (1.0 - 1e-4 * step) * norm) {
        accepted = 1;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) break;
    memcpy(g_f, g_ft, sizeof(double) * n);
    norm = residual(na, g_W, dt, g_f, g_r, g_s);
  }
  for (int k = 0; k < n; k++)
    if (!isfinite(g_f[k])) return;
  for (int a = 0; a < na; a++)
    for (int k = 0; k < 3; k++) g_pre[a].damp[k] = g_prev_f[g_pre[a].sph][k] = g_f[3 * a + k];
}

static void hertz_passive(const mjModel* m, mjData* d) {
  const int nv = (int)m->nv;
  const Law* L = &g_law;
  int na = 0;
  for (int i = 0; i < g_nsph; i++) {
    const Sphere* s = &g_sph[i];
    const mjtNum* xp = d->xpos + 3 * s->body;
    const mjtNum* xm = d->xmat + 9 * s->body;
    mjtNum c[3];
    mju_mulMatVec3(c, xm, s->local);
    c[0] += xp[0];
    c[1] += xp[1];
    c[2] += xp[2];
    const double delta = s->radius - c[2];  // flat ground z = 0, normal +z
    g_delta[i] = delta;
    if (delta <= 0.0) {
      g_fn[i] = 0.0;
      g_has_anchor[i] = 0;
      continue;
    }
    Pre* pr = &g_pre[na];
    pr->sph = i;
    pr->p[0] = c[0];
    pr->p[1] = c[1];
    pr->p[2] = 0.0;
    double* J = g_jac + 3 * na * nv;
    mj_jac(m, d, J, NULL, pr->p, s->body);
    for (int r = 0; r < 3; r++) {
      double acc = 0.0;
      for (int j = 0; j < nv; j++) acc += J[r * nv + j] * d->qvel[j];
      pr->v[r] = acc;
    }
    const double vp = -pr->v[2];
    double sg, dsg;
    if (fabs(vp) < L->vt) {
      sg = tanh(2.5 * vp / L->vt);
      dsg = 2.5 / L->vt * (1.0 - sg * sg);
    } else {
      sg = vp > 0 ? 0.99 : -0.99;
      dsg = 0.0;
    }
    const double elastic = L->kn * delta * sqrt(delta);
    double total = elastic * (1.0 + L->k * sg);
    if (total < 0.0) total = 0.0;
    const double slope = elastic * L->k * dsg;
    pr->elastic = elastic;
    memset(pr->D, 0, sizeof(pr->D));
    if (L->friction == FRICTION_TANH) {
      // friction enters as an explicit force, its slope is not part of D (explicit)
      pr->spring_t[0] = pr->spring_t[1] = pr->spring_t[2] = 0.0;
      pr->damp[0] = pr->damp[1] = 0.0;
      pr->damp[2] = total - elastic;
      pr->D[8] = -slope;
    } else {
      if (!g_has_anchor[i]) {
        memcpy(g_anchor[i], pr->p, sizeof(pr->p));
        g_has_anchor[i] = 1;
      }
      pr->spring_t[0] = -L->kb * (pr->p[0] - g_anchor[i][0]);
      pr->spring_t[1] = -L->kb * (pr->p[1] - g_anchor[i][1]);
      pr->spring_t[2] = 0.0;
      pr->damp[0] = -L->cb * pr->v[0];
      pr->damp[1] = -L->cb * pr->v[1];
      pr->damp[2] = total - elastic;
      pr->D[0] = -L->cb;
      pr->D[4] = -L->cb;
      pr->D[8] = -slope;
    }
    na++;
  }
  if (na == 0) {
    memset(g_prev_valid, 0, sizeof(g_prev_valid));
    g_calls++;
    return;
  }
  if (L->implicit && g_calls > 0) implicit_damping(m, d, na);
  memset(g_prev_valid, 0, sizeof(g_prev_valid));
  for (int a = 0; a < na; a++) g_prev_valid[g_pre[a].sph] = L->implicit == IMPLICIT_NEWTON && g_calls > 0;
  for (int a = 0; a < na; a++) {
    Pre* pr = &g_pre[a];
    const int i = pr->sph;
    double fnorm = pr->elastic + pr->damp[2];
    if (fnorm < 0.0) fnorm = 0.0;
    double f[3] = {0.0, 0.0, fnorm};
    if (L->friction == FRICTION_TANH) {
      const double vs = sqrt(pr->v[0] * pr->v[0] + pr->v[1] * pr->v[1]);
      if (vs > 1e-12) {
        const double scale = -L->mu * fnorm * tanh(vs / L->vf) / vs;
        f[0] = scale * pr->v[0];
        f[1] = scale * pr->v[1];
      }
    } else {
      double ft0 = pr->spring_t[0] + pr->damp[0], ft1 = pr->spring_t[1] + pr->damp[1];
      const double limit = L->mu * fnorm, mag = sqrt(ft0 * ft0 + ft1 * ft1);
      if (mag > limit) {
        const double sc = mag > 0.0 ? limit / mag : 0.0;
        ft0 *= sc;
        ft1 *= sc;
        g_anchor[i][0] = pr->p[0] + ft0 / L->kb;
        g_anchor[i][1] = pr->p[1] + ft1 / L->kb;
        g_sliding++;
      }
      f[0] = ft0;
      f[1] = ft1;
    }
    g_fn[i] = fnorm;
    const double* J = g_jac + 3 * a * nv;
    for (int j = 0; j < nv; j++) d->qfrc_passive[j] += J[j] * f[0] + J[nv + j] * f[1] + J[2 * nv + j] * f[2];
  }
  g_calls++;
}

// ---------------------------------------------------------------------------------------------
// Joint reference trajectory: piecewise linear q_ref, qd_ref = slope of the current segment.

typedef struct {
  int rows;
  double* t;  // rows
  double* q;  // rows x NJ, JOINT_NAMES order
} Plan;

static void die(const char* msg, const char* arg) {
  fprintf(stderr, "hertz_bench: %s%s\n", msg, arg ? arg : "");
  exit(2);
}

static Plan read_plan(const char* path) {
  FILE* f = fopen(path, "r");
  if (!f) die("cannot open plan ", path);
  Plan p = {0, NULL, NULL};
  char* line = NULL;
  size_t cap = 0;
  if (getline(&line, &cap, f) < 0) die("empty plan ", path);
  // header: map each column to t or a joint index
  int colmap[256];
  int ncol = 0, have_t = 0, have[NJ] = {0};
  for (char* tok = strtok(line, ",\r\n"); tok; tok = strtok(NULL, ",\r\n")) {
    while (*tok == ' ') tok++;
    if (ncol >= 256) die("too many columns in ", path);
    colmap[ncol] = -2;  // ignored column
    if (strcmp(tok, "t") == 0) {
      colmap[ncol] = -1;
      have_t = 1;
    }
    for (int j = 0; j < NJ; j++)
      if (strcmp(tok, JOINT_NAMES[j]) == 0) {
        // a repeated name: the last column wins (gaitlab's plan CSV has foot-pose columns such
        // as l_ankle_pitch before the joint block)
        for (int c = 0; c < ncol; c++)
          if (colmap[c] == j) colmap[c] = -2;
        colmap[ncol] = j;
        have[j] = 1;
      }
    ncol++;
  }
  if (!have_t) die("plan has no column t: ", path);
  for (int j = 0; j < NJ; j++)
    if (!have[j]) die("plan lacks joint column ", JOINT_NAMES[j]);
  int cap_rows = 1024;
  p.t = malloc(sizeof(double) * cap_rows);
  p.q = malloc(sizeof(double) * cap_rows * NJ);
  while (getline(&line, &cap, f) >= 0) {
    if (line[0] == '\n' || line[0] == '\0' || line[0] == '#') continue;
    if (p.rows == cap_rows) {
      cap_rows *= 2;
      if (cap_rows > MAX_ROWS) die("plan too long: ", path);
      p.t = realloc(p.t, sizeof(double) * cap_rows);
      p.q = realloc(p.q, sizeof(double) * cap_rows * NJ);
    }
    int c = 0;
    char* s = line;
    for (char* tok = strtok(s, ","); tok && c < ncol; tok = strtok(NULL, ","), c++) {
      double v = strtod(tok, NULL);
      if (colmap[c] == -1) p.t[p.rows] = v;
      else if (colmap[c] >= 0) p.q[p.rows * NJ + colmap[c]] = v;
    }
    if (c < ncol) die("short row in ", path);
    if (p.rows > 0 && !(p.t[p.rows] > p.t[p.rows - 1])) die("plan times not increasing in ", path);
    p.rows++;
  }
  free(line);
  fclose(f);
  if (p.rows < 1) die("plan has no rows: ", path);
  return p;
}

// Reference at time t; *cursor is a monotone segment index (reset to 0 for each run).
static inline void plan_ref(const Plan* p, double t, int* cursor, double* q, double* qd) {
  if (p->rows == 1 || t <= p->t[0]) {
    memcpy(q, p->q, sizeof(double) * NJ);
    memset(qd, 0, sizeof(double) * NJ);
    return;
  }
  if (t >= p->t[p->rows - 1]) {
    memcpy(q, p->q + (p->rows - 1) * NJ, sizeof(double) * NJ);
    memset(qd, 0, sizeof(double) * NJ);
    return;
  }
  int i = *cursor;
  while (i + 1 < p->rows - 1 && p->t[i + 1] <= t) i++;
  *cursor = i;
  const double h = p->t[i + 1] - p->t[i];
  const double a = (t - p->t[i]) / h;
  const double* q0 = p->q + i * NJ;
  const double* q1 = q0 + NJ;
  for (int j = 0; j < NJ; j++) {
    q[j] = q0[j] + a * (q1[j] - q0[j]);
    qd[j] = (q1[j] - q0[j]) / h;
  }
}

// ---------------------------------------------------------------------------------------------
// Servo: tau = kp (q_ref - q) + kd (qd_ref - qd), saturated at the URDF effort.

typedef struct {
  int qadr[NJ], dadr[NJ];
  double kp[NJ], kd[NJ], effort[NJ];
} Servo;

static inline void servo_apply(const Servo* sv, const mjModel* m, mjData* d, const double* qr,
                               const double* qdr) {
  (void)m;
  for (int j = 0; j < NJ; j++) {
    double tau = sv->kp[j] * (qr[j] - d->qpos[sv->qadr[j]]) + sv->kd[j] * (qdr[j] - d->qvel[sv->dadr[j]]);
    const double e = sv->effort[j];
    if (e > 0.0) {
      if (tau > e) tau = e;
      if (tau < -e) tau = -e;
    }
    d->qfrc_applied[sv->dadr[j]] = tau;
  }
}

// ---------------------------------------------------------------------------------------------

static double now(clockid_t id) {
  struct timespec ts;
  clock_gettime(id, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void parse_list(const char* s, double* out, int n, const char* what) {
  int i = 0;
  const char* p = s;
  while (i < n) {
    char* end;
    out[i++] = strtod(p, &end);
    if (end == p) die("bad number list for ", what);
    if (*end == ',') p = end + 1;
    else break;
  }
  if (i != n) die("wrong number of values for ", what);
}

// Set the initial state: trunk upright at the origin, joints at the plan's first row, zero
// velocity, trunk height such that the lowest sole sphere just touches z = 0.
static void initial_state(const mjModel* m, mjData* d, const Servo* sv, const Plan* p, int root_q) {
  mj_resetData(m, d);
  for (int j = 0; j < NJ; j++) d->qpos[sv->qadr[j]] = p->q[j];
  d->qpos[root_q + 0] = 0.0;
  d->qpos[root_q + 1] = 0.0;
  d->qpos[root_q + 2] = 0.0;
  d->qpos[root_q + 3] = 1.0;
  d->qpos[root_q + 4] = d->qpos[root_q + 5] = d->qpos[root_q + 6] = 0.0;
  mj_kinematics(m, d);
  double lowest = 1e9;
  for (int g = 0; g < m->ngeom; g++)
    if (m->geom_type[g] == mjGEOM_SPHERE) {
      double z = d->geom_xpos[3 * g + 2] - m->geom_size[3 * g];
      if (z < lowest) lowest = z;
    }
  // like crates/sim's placement: the spheres within 1 mm of the lowest one share the weight and
  // start at their static Hertz penetration (Law.R is the Hertz radius)
  int touching = 0;
  for (int g = 0; g < m->ngeom; g++)
    if (m->geom_type[g] == mjGEOM_SPHERE && d->geom_xpos[3 * g + 2] - m->geom_size[3 * g] - lowest < 1e-3) touching++;
  const double load = mj_getTotalmass(m) * -m->opt.gravity[2] / (touching > 0 ? touching : 1);
  const double delta = g_law.kn > 0 ? pow(load / g_law.kn, 2.0 / 3.0) : 0.0;
  d->qpos[root_q + 2] = -lowest - (g_start_static ? delta : 0.0);
  mj_forward(m, d);
  contact_reset();  // the step loop starts with no bristle anchors, like a fresh gaitlab world
}

int main(int argc, char** argv) {
  const char *model_path = NULL, *plan_path = NULL, *trace_path = NULL;
  const char* contact = "hertz";
  double dt = 0.001, duration = -1.0;
  int runs = 3;
  Law law = {1e7, 0.02, 0.5, 0.5, 0.8, 0.1, 5e4, 300.0, FRICTION_TANH, 0, 0, 0};
  double kp[NJ], kd[NJ];
  int have_gains = 0;
  for (int i = 1; i < argc; i++) {
    const char* a = argv[i];
    const char* v = (i + 1 < argc) ? argv[i + 1] : NULL;
#define OPT(name) (strcmp(a, name) == 0 && v && (i++, 1))
    if (OPT("--model")) model_path = v;
    else if (OPT("--plan")) plan_path = v;
    else if (OPT("--trace")) trace_path = v;
    else if (OPT("--contact")) contact = v;
    else if (OPT("--dt")) dt = atof(v);
    else if (OPT("--duration")) duration = atof(v);
    else if (OPT("--runs")) runs = atoi(v);
    else if (OPT("--E")) law.E = atof(v);
    else if (OPT("--R")) law.R = atof(v);
    else if (OPT("--Cr")) law.Cr = atof(v);
    else if (OPT("--vt")) law.vt = atof(v);
    else if (OPT("--mu")) law.mu = atof(v);
    else if (OPT("--vf")) law.vf = atof(v);
    else if (OPT("--kb")) law.kb = atof(v);
    else if (strcmp(a, "--warm-start") == 0) g_warm = 1;
    else if (OPT("--start")) {
      if (strcmp(v, "static") == 0) g_start_static = 1;
      else if (strcmp(v, "touch") == 0) g_start_static = 0;
      else die("--start must be static or touch: ", v);
    }
    else if (OPT("--cb")) law.cb = atof(v);
    else if (OPT("--friction")) {
      if (strcmp(v, "tanh") == 0) law.friction = FRICTION_TANH;
      else if (strcmp(v, "bristle") == 0) law.friction = FRICTION_BRISTLE;
      else die("--friction must be tanh or bristle: ", v);
    } else if (OPT("--implicit")) {
      if (strcmp(v, "off") == 0) law.implicit = IMPLICIT_OFF;
      else if (strcmp(v, "linear") == 0) law.implicit = IMPLICIT_LINEAR;
      else if (strcmp(v, "newton") == 0) law.implicit = IMPLICIT_NEWTON;
      else die("--implicit must be off, linear or newton: ", v);
    }
    else if (OPT("--kp")) { parse_list(v, kp, NJ, "--kp"); have_gains |= 1; }
    else if (OPT("--kd")) { parse_list(v, kd, NJ, "--kd"); have_gains |= 2; }
    else die("unknown or incomplete option ", a);
#undef OPT
  }
  if (!model_path || !plan_path || have_gains != 3) die("need --model, --plan, --kp and --kd", NULL);
  // none: no ground at all (the robot falls): the cost of MuJoCo's multibody step + servo alone
  const int hertz = strcmp(contact, "hertz") == 0;
  if (!hertz && strcmp(contact, "mujoco") != 0 && strcmp(contact, "none") != 0)
    die("--contact must be hertz, mujoco or none: ", contact);

  char err[1000] = "";
  mjModel* m = mj_loadXML(model_path, NULL, err, sizeof(err));
  if (!m) die("mj_loadXML failed: ", err);
  m->opt.timestep = dt;
  mjData* d = mj_makeData(m);

  Plan plan = read_plan(plan_path);
  if (duration <= 0.0) duration = plan.t[plan.rows - 1];
  const long nsteps = lround(duration / dt);

  Servo sv;
  for (int j = 0; j < NJ; j++) {
    int id = mj_name2id(m, mjOBJ_JOINT, JOINT_NAMES[j]);
    if (id < 0) die("model lacks joint ", JOINT_NAMES[j]);
    sv.qadr[j] = m->jnt_qposadr[id];
    sv.dadr[j] = m->jnt_dofadr[id];
    sv.kp[j] = kp[j];
    sv.kd[j] = kd[j];
    sv.effort[j] = m->jnt_actfrcrange[2 * id + 1];
  }
  const int trunk = mj_name2id(m, mjOBJ_BODY, "trunk");
  if (trunk < 0 || m->body_jntnum[trunk] != 1 || m->jnt_type[m->body_jntadr[trunk]] != mjJNT_FREE)
    die("trunk has no free joint", NULL);
  const int root_q = m->jnt_qposadr[m->body_jntadr[trunk]];
  const int root_v = m->jnt_dofadr[m->body_jntadr[trunk]];
  const int lfoot = mj_name2id(m, mjOBJ_BODY, "l_foot"), rfoot = mj_name2id(m, mjOBJ_BODY, "r_foot");

  // sole spheres: every sphere geom of the model (the URDF's 4 collision spheres per foot)
  for (int g = 0; g < m->ngeom; g++)
    if (m->geom_type[g] == mjGEOM_SPHERE) {
      if (g_nsph == MAX_SPHERES) die("too many spheres", NULL);
      g_sph[g_nsph].body = m->geom_bodyid[g];
      // geom_pos/geom_quat are relative to the body frame; spheres ignore the rotation
      for (int k = 0; k < 3; k++) g_sph[g_nsph].local[k] = m->geom_pos[3 * g + k];
      g_sph[g_nsph].radius = m->geom_size[3 * g];
      g_nsph++;
    }
  law.kn = 0.733 * law.E * sqrt(law.R);
  law.k = (1.0 - law.Cr * law.Cr) / (1.0 + law.Cr * law.Cr);
  g_law = law;
  g_jac = malloc(sizeof(double) * 3 * MAX_SPHERES * m->nv);
  g_minv = malloc(sizeof(double) * 3 * MAX_SPHERES * m->nv);
  g_sqrtinvd = malloc(sizeof(double) * m->nv);
  if (hertz) mjcb_passive = hertz_passive;
  else g_start_static = 0;  // the static Hertz penetration means nothing for the other modes
  // MuJoCo-contact mode: the XML already has a floor and colliding spheres; nothing to install.

  double q_ref[NJ], qd_ref[NJ];
  double cpu_us[64], wall_us[64];
  if (runs < 1 || runs > 64) die("--runs must be 1..64", NULL);
  for (int r = 0; r < runs; r++) {
    initial_state(m, d, &sv, &plan, root_q);
    int cursor = 0;
    const double c0 = now(CLOCK_THREAD_CPUTIME_ID), w0 = now(CLOCK_MONOTONIC);
    for (long s = 0; s < nsteps; s++) {
      plan_ref(&plan, d->time, &cursor, q_ref, qd_ref);
      servo_apply(&sv, m, d, q_ref, qd_ref);
      mj_step(m, d);
    }
    const double c1 = now(CLOCK_THREAD_CPUTIME_ID), w1 = now(CLOCK_MONOTONIC);
    cpu_us[r] = 1e6 * (c1 - c0) / (double)nsteps;
    wall_us[r] = 1e6 * (w1 - w0) / (double)nsteps;
  }

  // ---- untimed diagnostic run (same dynamics, extra bookkeeping)
  FILE* trace = trace_path ? fopen(trace_path, "w") : NULL;
  if (trace_path && !trace) die("cannot write ", trace_path);
  if (trace) {
    fprintf(trace, "t,trunk_x,trunk_y,trunk_z");
    for (int j = 0; j < NJ; j++) fprintf(trace, ",%s", JOINT_NAMES[j]);
    fprintf(trace, "\n");
  }
  initial_state(m, d, &sv, &plan, root_q);
  const double z_start = d->qpos[root_q + 2];
  int cursor = 0;
  double zmin = 1e9, tilt_max = 0.0, qerr_max = 0.0, taumax = 0.0;
  long nsat = 0, nflight = 0, nsingle = 0;
  double footw2 = 0.0;
  long nfootw = 0;
  const long last_half_s = lround(0.5 / dt);
  int ncontact_max = 0;
  for (long s = 0; s < nsteps; s++) {
    plan_ref(&plan, d->time, &cursor, q_ref, qd_ref);
    servo_apply(&sv, m, d, q_ref, qd_ref);
    for (int j = 0; j < NJ; j++) {
      double tau = fabs(d->qfrc_applied[sv.dadr[j]]);
      if (tau > taumax) taumax = tau;
      if (sv.effort[j] > 0 && tau >= sv.effort[j]) nsat++;
      double e = fabs(q_ref[j] - d->qpos[sv.qadr[j]]);
      if (e > qerr_max) qerr_max = e;
    }
    if (trace && s % 10 == 0) {
      fprintf(trace, "%.4f,%.9f,%.9f,%.9f", d->time, d->qpos[root_q], d->qpos[root_q + 1], d->qpos[root_q + 2]);
      for (int j = 0; j < NJ; j++) fprintf(trace, ",%.9f", d->qpos[sv.qadr[j]]);
      fprintf(trace, "\n");
    }
    mj_step(m, d);
    const double z = d->qpos[root_q + 2];
    if (z < zmin) zmin = z;
    // tilt: angle between the trunk z axis and the world z axis
    const double czz = d->xmat[9 * trunk + 8];
    const double tilt = acos(czz > 1.0 ? 1.0 : (czz < -1.0 ? -1.0 : czz));
    if (tilt > tilt_max) tilt_max = tilt;
    int nc = 0, nl = 0, nr = 0;
    if (hertz) {
      for (int i = 0; i < g_nsph; i++)
        if (g_delta[i] > 0.0) {
          nc++;
          nl += g_sph[i].body == lfoot;
          nr += g_sph[i].body == rfoot;
        }
    } else {
      nc = d->ncon;
      for (int c = 0; c < d->ncon; c++)
        for (int k = 0; k < 2; k++) {
          const int b = m->geom_bodyid[d->contact[c].geom[k]];
          nl += b == lfoot;
          nr += b == rfoot;
        }
    }
    if (nc > ncontact_max) ncontact_max = nc;
    if (nc == 0) nflight++;
    if ((nl == 0) != (nr == 0)) nsingle++;
    if (s >= nsteps - last_half_s) {
      for (int b = 0; b < 2; b++) {
        const int fb = b ? rfoot : lfoot;
        mjtNum vel[6];
        mj_objectVelocity(m, d, mjOBJ_BODY, fb, vel, 0);
        footw2 += vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2];
        nfootw++;
      }
    }
  }
  if (trace) fclose(trace);
  // contact state at the end (forces of the last mj_forward inside mj_step; recompute fresh)
  mj_forward(m, d);
  double fsum = 0.0, dsum = 0.0, dmin = 1e9, dmax = -1e9;
  int nin = 0;
  if (hertz) {
    for (int i = 0; i < g_nsph; i++) {
      fsum += g_fn[i];
      if (g_delta[i] > 0) {
        dsum += g_delta[i];
        nin++;
        if (g_delta[i] < dmin) dmin = g_delta[i];
        if (g_delta[i] > dmax) dmax = g_delta[i];
      }
    }
  } else {
    for (int c = 0; c < d->ncon; c++) {
      mjtNum cf[6];
      mj_contactForce(m, d, c, cf);
      fsum += cf[0];
      const double pen = -d->contact[c].dist;
      dsum += pen;
      nin++;
      if (pen < dmin) dmin = pen;
      if (pen > dmax) dmax = pen;
    }
  }
  if (nin == 0) dmin = dmax = 0.0;

  // ---- JSON report
  printf("{\n");
  printf("  \"mujoco_version\": \"%s\",\n", mj_versionString());
  printf("  \"contact\": \"%s\", \"dt\": %.6g, \"duration\": %.6g, \"steps\": %ld, \"runs\": %d,\n", contact, dt,
         duration, nsteps, runs);
  printf("  \"law\": {\"E\": %.6g, \"R\": %.6g, \"Cr\": %.6g, \"vt\": %.6g, \"mu\": %.6g, \"vf\": %.6g, "
         "\"friction\": \"%s\", \"kb\": %.6g, \"cb\": %.6g, \"implicit\": %s},\n",
         law.E, law.R, law.Cr, law.vt, law.mu, law.vf, law.friction == FRICTION_TANH ? "tanh" : "bristle", law.kb,
         law.cb, law.implicit == IMPLICIT_OFF ? "\"off\"" : law.implicit == IMPLICIT_LINEAR ? "\"linear\"" : "\"newton\"");
  printf("  \"start\": \"%s\",\n", g_start_static ? "static" : "touch");
  printf("  \"implicit_solves\": %ld, \"newton_iterations\": %ld,\n", g_solves, g_newton);
  printf("  \"sliding_sphere_steps\": %ld,\n", g_sliding);
  printf("  \"spheres\": %d, \"total_mass\": %.12g, \"nv\": %d,\n", g_nsph, mj_getTotalmass(m), (int)m->nv);
  printf("  \"cpu_us_per_step\": [");
  for (int r = 0; r < runs; r++) printf("%s%.4f", r ? ", " : "", cpu_us[r]);
  printf("],\n  \"wall_us_per_step\": [");
  for (int r = 0; r < runs; r++) printf("%s%.4f", r ? ", " : "", wall_us[r]);
  printf("],\n");
  printf("  \"trunk_start\": [0, 0, %.9f],\n", z_start);
  printf("  \"trunk_end\": [%.9f, %.9f, %.9f],\n", d->qpos[root_q], d->qpos[root_q + 1], d->qpos[root_q + 2]);
  printf("  \"trunk_end_vel\": [%.6g, %.6g, %.6g],\n", d->qvel[root_v], d->qvel[root_v + 1], d->qvel[root_v + 2]);
  printf("  \"trunk_z_min\": %.9f, \"tilt_max_rad\": %.6g, \"joint_err_max_rad\": %.6g,\n", zmin, tilt_max,
         qerr_max);
  printf("  \"tau_abs_max\": %.6g, \"saturated_joint_steps\": %ld, \"steps_without_contact\": %ld,\n", taumax, nsat,
         nflight);
  printf("  \"steps_single_support\": %ld,\n", nsingle);
  printf("  \"contacts_max\": %d, \"foot_angvel_rms_last_0_5s\": %.6g,\n", ncontact_max,
         nfootw ? sqrt(footw2 / (double)nfootw) : 0.0);
  printf("  \"end_normal_force_sum\": %.9g, \"end_contacts\": %d,\n", fsum, nin);
  printf("  \"end_penetration_mean\": %.9g, \"end_penetration_min\": %.9g, \"end_penetration_max\": %.9g,\n",
         nin ? dsum / nin : 0.0, dmin, dmax);
  printf("  \"end_joint_q\": [");
  for (int j = 0; j < NJ; j++) printf("%s%.9f", j ? ", " : "", d->qpos[sv.qadr[j]]);
  printf("],\n  \"end_sphere_penetration\": [");
  for (int i = 0; i < g_nsph; i++) printf("%s%.9g", i ? ", " : "", hertz ? g_delta[i] : 0.0);
  printf("],\n  \"end_sphere_force\": [");
  for (int i = 0; i < g_nsph; i++) printf("%s%.9g", i ? ", " : "", hertz ? g_fn[i] : 0.0);
  printf("],\n  \"end_sphere_center\": [");
  for (int i = 0; i < g_nsph; i++) {
    mjtNum c[3];
    mju_mulMatVec3(c, d->xmat + 9 * g_sph[i].body, g_sph[i].local);
    printf("%s[%.9f, %.9f, %.9f]", i ? ", " : "", c[0] + d->xpos[3 * g_sph[i].body],
           c[1] + d->xpos[3 * g_sph[i].body + 1], c[2] + d->xpos[3 * g_sph[i].body + 2]);
  }
  printf("],\n  \"end_sphere_body\": [");
  for (int i = 0; i < g_nsph; i++) printf("%s\"%s\"", i ? ", " : "", mj_id2name(m, mjOBJ_BODY, g_sph[i].body));
  printf("],\n  \"end_com\": [%.9f, %.9f, %.9f]\n}\n", d->subtree_com[3 * trunk], d->subtree_com[3 * trunk + 1],
         d->subtree_com[3 * trunk + 2]);

  free(g_jac);
  free(g_minv);
  free(g_sqrtinvd);
  free(plan.t);
  free(plan.q);
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
