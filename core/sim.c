/* A simulation of the reduced model: the state, the energy ledger, the exact Coulomb law's
 * stick/slip modes, and what the integrator needs (the right-hand side, the structured W,
 * events).
 *
 * State. With inertia (the paper's equations): y = (q, qd, W, E_friction, E_damping) in
 * the coordinates of eq 2.5. Inertialess (body.inertia = off, viscous only): y = (q, W,
 * E_friction, E_damping); the velocities follow from the balance of drag, elastic, damping
 * and actuator forces at every instant (the RFT limit of postulate iv), q' = v(q, t).
 * The ledger holds the actuator work W (eq 2.12), the energy dissipated by the environment
 * and by joint damping; U = T + V is computed from the state, so the balance W - Ed - dU
 * (eq 2.14) checks the integration itself.
 *
 * Note on eq 2.11: the paper sums the dissipated power over the N+1 free coordinates only,
 * but the environment and the joint damper also act on the prescribed coordinate theta_N;
 * that power is part of what the actuator pays for. The ledger therefore sums the
 * dissipation over the whole body, which is what makes W = Ed + dU close (README.md,
 * "Energy balance").
 *
 * The exact Coulomb law (eq 2.8 with the set-valued sign). Each link has two friction
 * components, tangential and normal, each with its bound mu m g. A component either
 * slips, with the full force against its direction of motion, or sticks: its velocity is
 * held at zero by a force inside the bound. Between events the mode is fixed and the
 * motion smooth: the sticking components' forces come from the acceleration-level
 * constraint (the regularised Delassus system, O(N) per component with the chain
 * recursion). Events: a slipping component's velocity reaching zero, or a sticking one's
 * force reaching its bound, located on the step's interpolant; there the box QP of
 * contact.c decides the new mode for every component at zero velocity, and the velocities
 * are projected onto the new sticking set (M-orthogonally). A sticking component does no
 * work: the ledger needs nothing more. Accumulating events (Zeno) end the run.
 *
 * The W of the Rosenbrock-W integrator (sim_w_prepare/sim_w_solve) is the structured part
 * of the Jacobian that makes the problem stiff: the inertia, h gamma times the derivative
 * of the smooth laws' forces (drag, regularised friction) and of the dampers, (h gamma)^2
 * times the joint springs; with sticking components, the same operator restricted to the
 * constraint's tangent space. It omits the velocity-product (gyroscopic, centripetal) terms
 * and the dependence of the forces on the links' angles, which are not stiff. Every linear
 * system is solved in O(N) by the recursion of chain.c.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

#define NC_MAX (2 * UL_MAX_LINKS)  /* friction components */

struct ulSim {
  ulParams p;
  int n, nq, ny;          /* links, N+1, length of y */
  int inertia, coulomb;
  double t;
  double y[UL_MAX_Y];
  double qd_now[UL_MAX_Q]; /* inertialess: the velocities at the current state */
  double u0;              /* U at t = 0, J */
  double e_scale;         /* characteristic energy of one cycle, J */
  double v_tol;           /* a friction component slower than this counts as at rest, m/s */
  int trial_pending;      /* auto: RODAS4 against DOPRI5 still to be tried (trial_method) */
  ulIntegratorState w;
  ulOde ode;

  /* exact Coulomb law: components c = 2 i + k (link i, k = 0 tangential, 1 normal) */
  int nc;                          /* components with friction (mu > 0) */
  int cl[NC_MAX], ck[NC_MAX];      /* component -> link, direction */
  double cbound[NC_MAX];           /* mu m g, N */
  signed char stuck[NC_MAX];       /* 1: sticks */
  signed char sigma[NC_MAX];       /* slipping: direction of motion, +1 / -1 */
  int ns, sidx[NC_MAX];            /* sticking components */
  double zs[NC_MAX];               /* their forces at the last evaluation, N */
  long events;
  double stick_time[NC_MAX];       /* s */
  double zeno_t[UL_ZENO_N];
  int zeno_k;
  /* event functions at the end of the last accepted step (the next one's start) */
  int ev_valid;
  double ev_t, ev_y[UL_MAX_Y], ev_g[NC_MAX];
  /* the state of the last complete rhs_inertia (ch and zs hold its kinematics and sticking
     forces): the integrator's last stage is often the end point the events look at next */
  int rc_valid;
  double rc_t, rc_y[UL_MAX_Y];

  /* W at the start of a step */
  double hg;
  ulChain wch;
  ulChainFactor wfac, mfac;
  double wI[UL_MAX_LINKS][3][3];   /* inertia at R */
  double wD[UL_MAX_LINKS][3][3];   /* -d(force)/d(twist) of the smooth laws, at R */
  int wns;                          /* sticking components when W was made */

  /* test probe: a constant force (world frame) at each link centre, N; its work counts as
     actuator work (ul_sim_set_probe; zero in every run of the library) */
  double probe[UL_MAX_LINKS][2];
  int have_probe;

  /* scratch */
  ulChain ch;
  ulChainFactor fac;
  ulChainSol sol, sol2;
  double* xc;    /* NC_MAX x nq: responses to unit component loads (M^-1 G^T) */
  double* wxc;   /* NC_MAX x nq: M^-1 G^T at the start of the step (W) */
  double* wda;   /* G M^-1 G^T there (factored) */
  double* yc;    /* NC_MAX x nq: W^-1 G^T */
  double* lamc;  /* NC_MAX: actuator torque response to unit component loads */
  double* da;    /* Delassus matrix (regularised, factored) */
  double* sa;    /* G W^-1 G^T (factored) */
  double* work;  /* NC_MAX^2 */
};

/* ---- friction components ----------------------------------------------------------- */

static void comp_dir(const ulChain* ch, int i, int k, double e[2]) {
  if (k == 0) {
    e[0] = ch->c[i];
    e[1] = ch->s[i];
  } else {
    e[0] = -ch->s[i];
    e[1] = ch->c[i];
  }
}

static double comp_vel(const ulChain* ch, int i, int k) {
  double e[2];
  comp_dir(ch, i, k, e);
  return e[0] * ch->vc[i][0] + e[1] * ch->vc[i][1];
}

/* Spatial force at R of a unit force along component (i, k) at the centre of link i. */
static void comp_load(const ulChain* ch, int i, int k, double (*load)[3]) {
  double e[2];
  comp_dir(ch, i, k, e);
  for (int j = 0; j < ch->n; ++j) load[j][0] = load[j][1] = load[j][2] = 0.0;
  /* (callers that add several loads use only row i) */
  const double* d = ch->d[i];
  load[i][0] = d[0] * e[1] - d[1] * e[0];
  load[i][1] = e[0];
  load[i][2] = e[1];
}

/* Linear response of component (i, k)'s velocity (or acceleration) to a solution without
 * velocity-product terms: e . (a_lin + alpha perp(d)). */
static double comp_lin(const ulChain* ch, const ulChainSol* s, int i, int k) {
  double e[2];
  comp_dir(ch, i, k, e);
  const double* a = s->a[i];
  const double* d = ch->d[i];
  return e[0] * (a[1] - a[0] * d[1]) + e[1] * (a[2] + a[0] * d[0]);
}

/* Rate of change of component (i, k)'s velocity in the solution s of the equations of
 * motion: e . a_centre + e' . v_centre, a_centre = a_R + alpha perp(d) + w perp(v). */
static double comp_rate(const ulChain* ch, const ulChainSol* s, int i, int k) {
  double e[2], ed[2];
  comp_dir(ch, i, k, e);
  const double w = ch->thd[i];
  const double* v = ch->vc[i];
  /* t' = w n, n' = -w t */
  if (k == 0) {
    ed[0] = -w * ch->s[i];
    ed[1] = w * ch->c[i];
  } else {
    ed[0] = -w * ch->c[i];
    ed[1] = -w * ch->s[i];
  }
  const double ax = s->a[i][1] - s->a[i][0] * ch->d[i][1] - w * v[1];
  const double ay = s->a[i][2] + s->a[i][0] * ch->d[i][0] + w * v[0];
  return e[0] * ax + e[1] * ay + ed[0] * v[0] + ed[1] * v[1];
}

static void rebuild_sidx(ulSim* s) {
  s->rc_valid = 0;
  s->ns = 0;
  for (int c = 0; c < s->nc; ++c) {
    if (s->stuck[c]) s->sidx[s->ns++] = c;
  }
}

/* ---- link forces ---------------------------------------------------------------------- */

/* Forces of the smooth laws and of the slipping Coulomb components (world frame, at the
 * link centres; skip: a component left out, e.g. the ones a mode decision is about), and
 * their power (dissipated, >= 0). */
static double link_forces(const ulSim* s, const ulChain* ch, const signed char* skip,
                          double (*fext)[3]) {
  const ulParams* p = &s->p;
  double pw = 0.0;
  for (int i = 0; i < ch->n; ++i) {
    const double c = ch->c[i], sn = ch->s[i];
    const double* vc = ch->vc[i];
    const double v[3] = {vc[0] * c + vc[1] * sn, -vc[0] * sn + vc[1] * c, ch->thd[i]};
    double f[3];
    ul_link_smooth_force(p, ch->m, ch->l, v, f);
    fext[i][0] = f[0] * c - f[1] * sn;
    fext[i][1] = f[0] * sn + f[1] * c;
    fext[i][2] = f[2];
  }
  for (int cc = 0; cc < s->nc; ++cc) {
    if (s->stuck[cc] || (skip && skip[cc])) continue;
    const int i = s->cl[cc];
    double e[2];
    comp_dir(ch, i, s->ck[cc], e);
    const double f = -s->sigma[cc] * s->cbound[cc];
    fext[i][0] += f * e[0];
    fext[i][1] += f * e[1];
  }
  for (int i = 0; i < ch->n; ++i) {
    pw -= fext[i][0] * ch->vc[i][0] + fext[i][1] * ch->vc[i][1] + fext[i][2] * ch->thd[i];
  }
  return pw;
}

/* Adds the test probe's forces to fext; returns their power (W). */
static double add_probe(const ulSim* s, const ulChain* ch, double (*fext)[3]) {
  if (!s->have_probe) return 0.0;
  double pw = 0.0;
  for (int i = 0; i < ch->n; ++i) {
    fext[i][0] += s->probe[i][0];
    fext[i][1] += s->probe[i][1];
    pw += s->probe[i][0] * ch->vc[i][0] + s->probe[i][1] * ch->vc[i][1];
  }
  return pw;
}

/* Unit-load responses of the listed components in the factor fac at state ch: xc rows
 * (generalised accelerations), lamc, and their mutual responses a (m x m). */
static void unit_responses(ulSim* s, const ulChain* ch, const ulChainFactor* fac, const int* list,
                           int m, double* xc, double* lamc, double* a) {
  double load[UL_MAX_LINKS][3];
  for (int k = 0; k < m; ++k) {
    const int c = list[k];
    comp_load(ch, s->cl[c], s->ck[c], load);
    ul_chain_solve(ch, fac, (const double (*)[3])load, NULL, 0.0, s->cl[c], &s->sol2);
    if (xc) ul_chain_to_q(ch, &s->sol2, s->sol2.root_lin, 0, xc + (size_t)k * s->nq);
    if (lamc) lamc[k] = s->sol2.lambda;
    for (int r = 0; r < m; ++r) a[r * m + k] = comp_lin(ch, &s->sol2, s->cl[list[r]], s->ck[list[r]]);
  }
  /* symmetric in exact arithmetic: symmetrise the round-off */
  for (int r = 0; r < m; ++r) {
    for (int k = r + 1; k < m; ++k) a[r * m + k] = a[k * m + r] = 0.5 * (a[r * m + k] + a[k * m + r]);
  }
}

/* ---- right-hand sides ------------------------------------------------------------------ */

static ulStatus rhs_inertia(void* ctx, double t, const double* y, double* ydot) {
  ulSim* s = (ulSim*)ctx;
  const int nq = s->nq, n = s->n;
  ulChain* ch = &s->ch;
  double fext[UL_MAX_LINKS][3], lam = 0.0;
  s->rc_valid = 0;
  ul_chain_kinematics(&s->p, t, y, y + nq, ch);
  double p_fric = link_forces(s, ch, NULL, fext);
  const double p_probe = add_probe(s, ch, fext);
  double* qdd = ydot + nq;
  ulStatus st = ul_forward(&s->p, ch, (const double (*)[3])fext, &s->fac, &s->sol, qdd, &lam);
  if (st != UL_OK) return st;
  if (s->ns > 0) {
    /* sticking components: forces z with (A + delta I) z = -rate, A the Delassus matrix;
       their effect on the accelerations by one more solve with all of them as loads */
    const int m = s->ns;
    unit_responses(s, ch, &s->fac, s->sidx, m, NULL, NULL, s->da);
    double z[NC_MAX];
    for (int k = 0; k < m; ++k) z[k] = -comp_rate(ch, &s->sol, s->cl[s->sidx[k]], s->ck[s->sidx[k]]);
    const int how = ul_chol_safe(m, s->da, s->work);
    if (!how) return UL_ERR_NUMERIC;
    ul_chol_safe_solve(m, s->da, s->work, how, z);
    double load[UL_MAX_LINKS][3], one[UL_MAX_LINKS][3], dq[UL_MAX_Q];
    memset(load, 0, sizeof(double) * 3 * (size_t)n);
    int first = n;
    for (int k = 0; k < m; ++k) {
      const int c = s->sidx[k], i = s->cl[c];
      comp_load(ch, i, s->ck[c], one);
      for (int r = 0; r < 3; ++r) load[i][r] += z[k] * one[i][r];
      if (i < first) first = i;
      s->zs[k] = z[k];
      p_fric -= z[k] * comp_vel(ch, i, s->ck[c]);
    }
    ul_chain_solve(ch, &s->fac, (const double (*)[3])load, NULL, 0.0, first, &s->sol2);
    ul_chain_to_q(ch, &s->sol2, s->sol2.root_lin, 0, dq);
    for (int i = 0; i < nq; ++i) qdd[i] += dq[i];
    lam += s->sol2.lambda;
  }
  memcpy(ydot, y + nq, sizeof(double) * nq);
  ydot[2 * nq + 0] = lam * ch->thd[n - 1] + p_probe;
  ydot[2 * nq + 1] = p_fric;
  ydot[2 * nq + 2] = ul_damping_power(&s->p, ch);
  if (!(isfinite(lam) && isfinite(p_fric))) return UL_ERR_NUMERIC;
  s->rc_valid = 1;
  s->rc_t = t;
  memcpy(s->rc_y, y, sizeof(double) * (size_t)s->ny);
  return UL_OK;
}

/* Drag tensor (or any -d(force)/d(twist)) of link i at R, from the link-frame Jacobian j. */
static void link_d_at_r(const ulChain* ch, int i, const double j[3][3], double out[3][3]) {
  /* link frame (vt, vn, w) -> world (w, vx, vy): v_local = Q^T v, f = Q f_local */
  const double c = ch->c[i], sn = ch->s[i];
  /* world-order matrix Q (3x3) mapping local (vt, vn, w) to world (w, vx, vy) */
  const double Q[3][3] = {{0.0, 0.0, 1.0}, {c, -sn, 0.0}, {sn, c, 0.0}};
  double tmp[3][3], dc[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) tmp[r][k] = Q[r][0] * j[0][k] + Q[r][1] * j[1][k] + Q[r][2] * j[2][k];
  }
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) dc[r][k] = -(tmp[r][0] * Q[k][0] + tmp[r][1] * Q[k][1] + tmp[r][2] * Q[k][2]);
  }
  ul_spatial_at((const double (*)[3])dc, ch->d[i], out);
}

static void smooth_jacobian_at_r(const ulSim* s, const ulChain* ch, int i, double out[3][3]) {
  const double c = ch->c[i], sn = ch->s[i];
  const double* vc = ch->vc[i];
  const double v[3] = {vc[0] * c + vc[1] * sn, -vc[0] * sn + vc[1] * c, ch->thd[i]};
  double j[3][3];
  ul_link_smooth_jacobian(&s->p, ch->m, ch->l, v, j);
  link_d_at_r(ch, i, (const double (*)[3])j, out);
}

/* Inertialess: the velocities of the state (positions in ch) into ch (rates and centre
 * velocities) and qd; the actuator torque. */
static ulStatus inertialess_velocity(ulSim* s, double t, const double* q, double* qd, double* lam) {
  ulChain* ch = &s->ch;
  const int n = s->n;
  ul_chain_kinematics(&s->p, t, q, NULL, ch);
  double A[UL_MAX_LINKS][3][3], load[UL_MAX_LINKS][3], tau[UL_MAX_LINKS];
  for (int i = 0; i < n; ++i) {
    smooth_jacobian_at_r(s, ch, i, A[i]);
    load[i][0] = load[i][1] = load[i][2] = 0.0;
  }
  for (int j = 0; j < n - 1; ++j) tau[j] = -s->p.stiffness[j] * (ch->th[j] - ch->th[j + 1]);
  ul_chain_factor(ch, (const double (*)[3][3])A, s->p.damping, &s->fac);
  if (!ul_chain_factor_ok(&s->fac)) return UL_ERR_NUMERIC;
  ul_chain_solve(ch, &s->fac, (const double (*)[3])load, tau, ch->thd[n - 1], 0, &s->sol);
  ul_chain_to_q(ch, &s->sol, s->sol.root_lin, 0, qd);
  *lam = s->sol.lambda;
  ul_chain_kinematics(&s->p, t, q, qd, ch);
  for (int i = 0; i < s->nq; ++i) {
    if (!isfinite(qd[i])) return UL_ERR_NUMERIC;
  }
  return isfinite(*lam) ? UL_OK : UL_ERR_NUMERIC;
}

static ulStatus rhs_inertialess(void* ctx, double t, const double* y, double* ydot) {
  ulSim* s = (ulSim*)ctx;
  const int nq = s->nq;
  double lam = 0.0, fext[UL_MAX_LINKS][3];
  ulStatus st = inertialess_velocity(s, t, y, ydot, &lam);
  if (st != UL_OK) return st;
  ydot[nq + 0] = lam * s->ch.thd[s->n - 1];
  ydot[nq + 1] = link_forces(s, &s->ch, NULL, fext);
  ydot[nq + 2] = ul_damping_power(&s->p, &s->ch);
  return UL_OK;
}

/* ---- the structured W -------------------------------------------------------------------- */

static ulStatus w_prepare(void* ctx, double t, const double* y, const double* f0, double hg) {
  ulSim* s = (ulSim*)ctx;
  (void)f0;
  const int n = s->n;
  ulChain* ch = &s->wch;
  s->hg = hg;
  double A[UL_MAX_LINKS][3][3], dj[UL_MAX_LINKS];
  if (!s->inertia) {
    /* (C + hg K): drag at R and b + hg k on the joints */
    ul_chain_kinematics(&s->p, t, y, NULL, ch);
    for (int i = 0; i < n; ++i) smooth_jacobian_at_r(s, ch, i, s->wD[i]);
    for (int j = 0; j < n - 1; ++j) dj[j] = s->p.damping[j] + hg * s->p.stiffness[j];
    ul_chain_factor(ch, (const double (*)[3][3])s->wD, dj, &s->wfac);
    return ul_chain_factor_ok(&s->wfac) ? UL_OK : UL_ERR_NUMERIC;
  }
  /* M + hg C + hg^2 K */
  ul_chain_kinematics(&s->p, t, y, y + s->nq, ch);
  for (int i = 0; i < n; ++i) {
    ul_spatial_inertia(ch->m, ch->J, ch->d[i], s->wI[i]);
    smooth_jacobian_at_r(s, ch, i, s->wD[i]);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) A[i][r][c] = s->wI[i][r][c] + hg * s->wD[i][r][c];
    }
  }
  for (int j = 0; j < n - 1; ++j) dj[j] = hg * s->p.damping[j] + hg * hg * s->p.stiffness[j];
  ul_chain_factor(ch, (const double (*)[3][3])A, dj, &s->wfac);
  if (!ul_chain_factor_ok(&s->wfac)) return UL_ERR_NUMERIC;
  s->wns = s->ns;
  if (s->ns > 0) {
    /* the M-orthogonal split needs M^-1 G^T and G M^-1 G^T; the tangent-space solve
       W^-1 G^T and G W^-1 G^T */
    const int m = s->ns;
    ul_chain_factor(ch, (const double (*)[3][3])s->wI, NULL, &s->mfac);
    if (!ul_chain_factor_ok(&s->mfac)) return UL_ERR_NUMERIC;
    unit_responses(s, ch, &s->mfac, s->sidx, m, s->wxc, NULL, s->wda);
    if (!ul_chol_safe(m, s->wda, s->work)) return UL_ERR_NUMERIC;
    unit_responses(s, ch, &s->wfac, s->sidx, m, s->yc, NULL, s->sa);
    if (!ul_chol_safe(m, s->sa, s->work)) return UL_ERR_NUMERIC;
  }
  return UL_OK;
}

/* Component velocities G x of a generalised velocity x (no drive). */
static void comp_of(const ulSim* s, const ulChain* ch, const double* x, double* g) {
  double tw[UL_MAX_LINKS][3];
  ul_chain_twists(ch, x, 0.0, tw);
  for (int k = 0; k < s->wns; ++k) {
    const int c = s->sidx[k], i = s->cl[c];
    double e[2];
    comp_dir(ch, i, s->ck[c], e);
    const double* d = ch->d[i];
    g[k] = e[0] * (tw[i][1] - tw[i][0] * d[1]) + e[1] * (tw[i][2] + tw[i][0] * d[0]);
  }
}

/* Loads of the W right-hand side: hg I V(rv) - hg D V(xn) on the links, and on the joints
 * -hg^2 k psi(rq) - hg (b + hg k) psi(xn). rv, xn may be NULL. */
static void w_loads(const ulSim* s, const double* rv, const double* xn, const double* rq,
                    double (*load)[3], double* tau) {
  const ulChain* ch = &s->wch;
  const int n = s->n;
  const double hg = s->hg;
  double tv[UL_MAX_LINKS][3], tn[UL_MAX_LINKS][3];
  if (rv) ul_chain_twists(ch, rv, 0.0, tv);
  if (xn) ul_chain_twists(ch, xn, 0.0, tn);
  for (int i = 0; i < n; ++i) {
    for (int r = 0; r < 3; ++r) {
      double acc = 0.0;
      for (int c = 0; c < 3; ++c) {
        if (rv) acc += hg * s->wI[i][r][c] * tv[i][c];
        if (xn) acc -= hg * s->wD[i][r][c] * tn[i][c];
      }
      load[i][r] = acc;
    }
  }
  for (int j = 0; j < n - 1; ++j) {
    const double k = s->p.stiffness[j], b = s->p.damping[j];
    const double pq = rq[2 + j] - ((j + 1 < n - 1) ? rq[3 + j] : 0.0);
    double t = -hg * hg * k * pq;
    if (xn) {
      const double px = xn[2 + j] - ((j + 1 < n - 1) ? xn[3 + j] : 0.0);
      t -= hg * (b + hg * k) * px;
    }
    tau[j] = t;
  }
}

static ulStatus w_solve(void* ctx, double* x) {
  ulSim* s = (ulSim*)ctx;
  const int nq = s->nq, n = s->n;
  const ulChain* ch = &s->wch;
  const double hg = s->hg;
  double load[UL_MAX_LINKS][3], tau[UL_MAX_LINKS];
  if (!s->inertia) {
    /* (C + hg K) x = hg C r: C r as loads D V(r) and joint torques b psi(r) */
    double tw[UL_MAX_LINKS][3];
    ul_chain_twists(ch, x, 0.0, tw);
    for (int i = 0; i < n; ++i) {
      for (int r = 0; r < 3; ++r) {
        load[i][r] = hg * (s->wD[i][r][0] * tw[i][0] + s->wD[i][r][1] * tw[i][1] + s->wD[i][r][2] * tw[i][2]);
      }
    }
    for (int j = 0; j < n - 1; ++j) {
      tau[j] = hg * s->p.damping[j] * (x[2 + j] - ((j + 1 < n - 1) ? x[3 + j] : 0.0));
    }
    ul_chain_solve(ch, &s->wfac, (const double (*)[3])load, tau, 0.0, 0, &s->sol2);
    ul_chain_to_q(ch, &s->sol2, s->sol2.root_lin, 0, x);
    for (int i = nq; i < nq + 3; ++i) x[i] *= hg;
    return UL_OK;
  }
  double* rq = x;
  double* rv = x + nq;
  double xv[UL_MAX_Q];
  if (s->wns == 0) {
    w_loads(s, rv, NULL, rq, load, tau);
    ul_chain_solve(ch, &s->wfac, (const double (*)[3])load, tau, 0.0, 0, &s->sol2);
    ul_chain_to_q(ch, &s->sol2, s->sol2.root_lin, 0, xv);
  } else {
    /* split r_v M-orthogonally: r_N = M^-1 G^T (G M^-1 G^T)^-1 G r_v, x_N = hg r_N, then the
       tangent part from the KKT system of W restricted to G x = 0 */
    const int m = s->wns;
    double g[NC_MAX], rt[UL_MAX_Q], xn[UL_MAX_Q];
    comp_of(s, ch, rv, g);
    ul_chol_solve(m, s->wda, g);
    for (int i = 0; i < nq; ++i) {
      double acc = 0.0;
      for (int k = 0; k < m; ++k) acc += g[k] * s->wxc[(size_t)k * nq + i];
      rt[i] = rv[i] - acc;
      xn[i] = hg * acc;
    }
    w_loads(s, rt, xn, rq, load, tau);
    ul_chain_solve(ch, &s->wfac, (const double (*)[3])load, tau, 0.0, 0, &s->sol2);
    ul_chain_to_q(ch, &s->sol2, s->sol2.root_lin, 0, xv);
    comp_of(s, ch, xv, g);
    ul_chol_solve(m, s->sa, g);
    for (int i = 0; i < nq; ++i) {
      double acc = xv[i];
      for (int k = 0; k < m; ++k) acc -= g[k] * s->yc[(size_t)k * nq + i];
      xv[i] = acc + xn[i];
    }
  }
  for (int i = 0; i < nq; ++i) {
    x[i] = hg * (rq[i] + xv[i]);
    x[nq + i] = xv[i];
  }
  for (int i = 2 * nq; i < 2 * nq + 3; ++i) x[i] *= hg;
  return UL_OK;
}

/* ---- events of the exact Coulomb law ------------------------------------------------ */

/* Event functions at (t, y): a slipping component's sigma v (it reaches 0 from above), a
 * sticking one's bound - |z|. Slipping components need only the kinematics; with
 * sticking ones the forces need the equations of motion (with_stuck). */
static ulStatus event_values(ulSim* s, double t, const double* y, int with_stuck, double* g) {
  if (s->rc_valid && s->rc_t == t && memcmp(s->rc_y, y, sizeof(double) * (size_t)s->ny) == 0) {
    for (int k = 0; k < s->ns; ++k) g[s->sidx[k]] = s->cbound[s->sidx[k]] - fabs(s->zs[k]);
  } else if (with_stuck && s->ns > 0) {
    double ydot[UL_MAX_Y];
    ulStatus st = rhs_inertia(s, t, y, ydot); /* kinematics in s->ch, forces in s->zs */
    if (st != UL_OK) return st;
    for (int k = 0; k < s->ns; ++k) g[s->sidx[k]] = s->cbound[s->sidx[k]] - fabs(s->zs[k]);
  } else {
    s->rc_valid = 0;
    ul_chain_kinematics(&s->p, t, y, y + s->nq, &s->ch);
  }
  for (int c = 0; c < s->nc; ++c) {
    if (!s->stuck[c]) g[c] = s->sigma[c] * comp_vel(&s->ch, s->cl[c], s->ck[c]);
  }
  return UL_OK;
}

/* Component c's event function plus off at (t, y), for ul_event_root. */
typedef struct EventOne {
  ulSim* s;
  int c;
  double off;
} EventOne;

static ulStatus event_one(void* ctx, double t, const double* y, double* g) {
  const EventOne* e = (const EventOne*)ctx;
  double gv[NC_MAX];
  ulStatus st = event_values(e->s, t, y, e->s->stuck[e->c], gv);
  if (st != UL_OK) return st;
  *g = gv[e->c] + e->off;
  return UL_OK;
}

/* Samples of the step where the event functions are checked: the slipping components'
 * (cheap: kinematics) at every quarter, the sticking forces at the ends and the middle. */
#define EV_K 4

static ulStatus event_find(void* ctx, double t0, double h, const double* y0, const double* f0,
                           const double* y1, const double* f1, double* theta) {
  ulSim* s = (ulSim*)ctx;
  const int ny = s->ny, nc = s->nc;
  double g[EV_K + 1][NC_MAX], yt[UL_MAX_Y];
  ulStatus st;
  *theta = 2.0;
  /* the start: the end of the last step, unless the mode or the state changed since */
  if (s->ev_valid && s->ev_t == t0 && memcmp(s->ev_y, y0, sizeof(double) * ny) == 0) {
    memcpy(g[0], s->ev_g, sizeof(double) * nc);
  } else if ((st = event_values(s, t0, y0, 1, g[0])) != UL_OK) {
    return st;
  }
  /* the end first: the integrator's last evaluation was there (cached in rhs_inertia) */
  for (int kk = 0; kk < EV_K; ++kk) {
    const int k = kk ? kk : EV_K;
    const double th = (double)k / EV_K;
    const double* yk = y1;
    if (k < EV_K) {
      ul_hermite(ny, h, y0, f0, y1, f1, th, yt);
      yk = yt;
    }
    /* sticking forces at the middle and the end; in between, interpolated linearly
       (only a bracket is wanted here) */
    const int with_stuck = (k == EV_K / 2 || k == EV_K);
    if ((st = event_values(s, t0 + th * h, yk, with_stuck, g[k])) != UL_OK) return st;
  }
  for (int j = 0; j < s->ns; ++j) {
    const int c = s->sidx[j];
    for (int k = 1; k < EV_K; ++k) {
      if (k == EV_K / 2) continue;
      const int k0 = (k < EV_K / 2) ? 0 : EV_K / 2, k1 = k0 + EV_K / 2;
      const double w = (double)(k - k0) / (k1 - k0);
      g[k][c] = (1.0 - w) * g[k0][c] + w * g[k1][c];
    }
  }
  s->ev_valid = 1;
  s->ev_t = t0 + h;
  memcpy(s->ev_y, y1, sizeof(double) * ny);
  memcpy(s->ev_g, g[EV_K], sizeof(double) * nc);
  /* a sticking force already past its bound at the start (a residue of the last event's
     projection): the mode must be decided again right away */
  for (int j = 0; j < s->ns; ++j) {
    const int c = s->sidx[j];
    if (g[0][c] < -UL_BOUND_TOL * s->cbound[c]) {
      *theta = 0.0;
      return UL_OK;
    }
  }
  /* the first sample interval where some component's event function goes from > 0 to
     <= 0; for a slipping component also sigma v + v_tol: one that set off at rest but
     turned the other way at once (its acceleration was zero when the mode was decided)
     is decided again as soon as it moves against its sign by v_tol */
  for (int k = 0; k < EV_K; ++k) {
    double best = 2.0;
    for (int c = 0; c < nc; ++c) {
      for (int pass = 0; pass < (s->stuck[c] ? 1 : 2); ++pass) {
        const double off = pass ? s->v_tol : 0.0;
        if (!(g[k][c] + off > 0.0 && g[k + 1][c] + off <= 0.0)) continue;
        double root;
        EventOne one = {s, c, off};
        if ((st = ul_event_root(ny, t0, h, y0, f0, y1, f1, event_one, &one, (double)k / EV_K, g[k][c] + off,
                                (double)(k + 1) / EV_K, g[k + 1][c] + off, &root)) != UL_OK) {
          return st;
        }
        if (root < best) best = root;
      }
    }
    if (best <= 1.0) {
      *theta = best;
      return UL_OK;
    }
  }
  return UL_OK;
}

/* Decides the mode of every component at zero velocity (or that must be decided: in[c])
 * at state y by the box QP, sets stuck/sigma, and projects the velocities onto the new
 * sticking set. force_slip: a component that must leave the stuck set (its force reached
 * the bound) if the QP would keep every mode as it was; -1 for none. */
static ulStatus mode_decide(ulSim* s, double t, double* y, const signed char* in, int force_slip,
                            int* changed_out, char* err, size_t err_sz) {
  const int nq = s->nq;
  ulChain* ch = &s->ch;
  int list[NC_MAX], m = 0;
  s->rc_valid = 0;
  for (int c = 0; c < s->nc; ++c) {
    if (in[c]) list[m++] = c;
  }
  if (changed_out) *changed_out = 0;
  if (m == 0) return UL_OK;
  signed char old_stuck[NC_MAX], old_sigma[NC_MAX];
  memcpy(old_stuck, s->stuck, sizeof old_stuck);
  memcpy(old_sigma, s->sigma, sizeof old_sigma);
  signed char skip[NC_MAX];
  memcpy(skip, in, sizeof skip);
  for (int attempt = 0; attempt < 2; ++attempt) {
    /* accelerations of the listed components without their friction forces */
    double fext[UL_MAX_LINKS][3], qdd[UL_MAX_Q], lam;
    ul_chain_kinematics(&s->p, t, y, y + nq, ch);
    for (int k = 0; k < m; ++k) s->stuck[list[k]] = 0; /* out of the stuck set while deciding */
    link_forces(s, ch, skip, fext);
    add_probe(s, ch, fext);
    ulStatus st = ul_forward(&s->p, ch, (const double (*)[3])fext, &s->fac, &s->sol, qdd, &lam);
    if (st != UL_OK) return ul_fail(st, err, err_sz, "singular equations of motion at t = %.9g s", t);
    double b[NC_MAX], bound[NC_MAX], z[NC_MAX];
    int state[NC_MAX];
    for (int k = 0; k < m; ++k) {
      b[k] = comp_rate(ch, &s->sol, s->cl[list[k]], s->ck[list[k]]);
      bound[k] = s->cbound[list[k]];
    }
    unit_responses(s, ch, &s->fac, list, m, s->xc, NULL, s->da);
    ul_regularise(m, s->da);
    if (!ul_boxqp(m, s->da, b, bound, z, state, s->work)) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                     "undecidable stick/slip mode at t = %.9g s (%d friction components at rest)", t,
                     m);
    }
    int changed = 0;
    for (int k = 0; k < m; ++k) {
      const int c = list[k];
      s->stuck[c] = (state[k] == 0);
      if (state[k] != 0) s->sigma[c] = (signed char)(-state[k]); /* force +bound: moving -1 */
      if (s->stuck[c] != old_stuck[c] || (!s->stuck[c] && s->sigma[c] != old_sigma[c])) changed = 1;
    }
    if (changed || force_slip < 0 || attempt == 1) break;
    /* a force at its bound with the mode unchanged (a tie): the component slips */
    int fk = -1;
    for (int k = 0; k < m; ++k) {
      if (list[k] == force_slip) fk = k;
    }
    if (fk < 0) break;
    s->stuck[force_slip] = 0;
    s->sigma[force_slip] = (signed char)(z[fk] > 0.0 ? -1 : 1);
    skip[force_slip] = 0; /* its slip force is now given, not decided */
    list[fk] = list[--m];
    if (m == 0) break;
  }
  rebuild_sidx(s);
  if (changed_out) {
    for (int c = 0; c < s->nc; ++c) {
      if (s->stuck[c] != old_stuck[c] || (!s->stuck[c] && s->sigma[c] != old_sigma[c])) *changed_out = 1;
    }
  }
  /* project the velocities onto the sticking set: qd -= M^-1 G^T (G M^-1 G^T)^-1 G qd */
  if (s->ns > 0) {
    const int ms = s->ns;
    ul_chain_kinematics(&s->p, t, y, y + nq, ch);
    double lam = 0.0, qdd[UL_MAX_Q], fext[UL_MAX_LINKS][3];
    link_forces(s, ch, NULL, fext);
    add_probe(s, ch, fext);
    if (ul_forward(&s->p, ch, (const double (*)[3])fext, &s->fac, &s->sol, qdd, &lam) != UL_OK) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz, "singular equations of motion at t = %.9g s", t);
    }
    unit_responses(s, ch, &s->fac, s->sidx, ms, s->xc, NULL, s->da);
    const int how = ul_chol_safe(ms, s->da, s->work);
    if (!how) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz, "undecidable stick/slip mode at t = %.9g s", t);
    }
    double w[NC_MAX];
    for (int k = 0; k < ms; ++k) w[k] = comp_vel(ch, s->cl[s->sidx[k]], s->ck[s->sidx[k]]);
    ul_chol_safe_solve(ms, s->da, s->work, how, w);
    for (int k = 0; k < ms; ++k) {
      for (int i = 0; i < nq; ++i) y[nq + i] -= w[k] * s->xc[(size_t)k * nq + i];
    }
  }
  return UL_OK;
}

static ulStatus event_apply(void* ctx, double t, double* y, char* err, size_t err_sz) {
  ulSim* s = (ulSim*)ctx;
  const int nq = s->nq;
  ulChain* ch = &s->ch;
  double g[NC_MAX];
  s->ev_valid = 0;
  ulStatus st = event_values(s, t, y, 1, g);
  if (st != UL_OK) return ul_fail(st, err, err_sz, "singular equations of motion at t = %.9g s", t);
  /* the components to decide: every sticking one, and the slipping ones now at rest (or
     just past it) */
  signed char in[NC_MAX];
  int force_slip = -1;
  double worst = 0.0;
  ul_chain_kinematics(&s->p, t, y, y + nq, ch);
  for (int c = 0; c < s->nc; ++c) {
    in[c] = s->stuck[c] || (s->sigma[c] * comp_vel(ch, s->cl[c], s->ck[c]) <= s->v_tol);
    if (s->stuck[c] && g[c] <= worst) {
      worst = g[c];
      force_slip = c;
    }
  }
  if (force_slip < 0) {
    /* no sticking force is past its bound: the one closest to it is the candidate */
    double best = INFINITY;
    for (int c = 0; c < s->nc; ++c) {
      if (s->stuck[c] && g[c] < best) {
        best = g[c];
        force_slip = (g[c] <= UL_BOUND_TOL * s->cbound[c]) ? c : -1;
      }
    }
  }
  int changed = 0;
  if ((st = mode_decide(s, t, y, in, force_slip, &changed, err, err_sz)) != UL_OK) return st;
  if (!changed) return UL_OK; /* an event is a change of mode */
  s->events++;
  /* accumulating events (Zeno): UL_ZENO_N events within UL_ZENO_SPAN periods */
  const double span = UL_ZENO_SPAN * 2.0 * UL_PI / s->p.omega;
  const double oldest = s->zeno_t[s->zeno_k];
  s->zeno_t[s->zeno_k] = t;
  s->zeno_k = (s->zeno_k + 1) % UL_ZENO_N;
  if (s->events > UL_ZENO_N && t - oldest < span) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                   "accumulating stick/slip events (Zeno) at t = %.9g s: %d events within %.3g s",
                   t, UL_ZENO_N, t - oldest);
  }
  return UL_OK;
}

/* ---- checks after every step ------------------------------------------------------------- */

static ulStatus accepted(void* ctx, double t0, double h, const double* y, char* err, size_t err_sz) {
  ulSim* s = (ulSim*)ctx;
  const double t = t0 + h;
  for (int k = 0; k < s->ns; ++k) s->stick_time[s->sidx[k]] += h;
  for (int i = 0; i < s->ny; ++i) {
    if (!isfinite(y[i])) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz, "non-finite state (component %d) at t = %.9g s", i, t);
    }
  }
  if (!s->inertia) {
    double lam;
    ulStatus st = inertialess_velocity(s, t, y, s->qd_now, &lam);
    if (st != UL_OK) return ul_fail(st, err, err_sz, "singular drag balance at t = %.9g s", t);
  }
  ulSample smp;
  s->t = t; /* ul_sim_sample reads the state at s->t; y is s->y */
  ul_sim_sample(s, &smp);
  return ul_sample_check(&s->p, &smp, s->u0, s->e_scale, fmax(1e-3, 1e3 * s->p.rtol), "", err,
                         err_sz);
}

/* ---- the choice of method (run.integrator = auto) -------------------------------------- */

/* Largest rates of the structured operator in the initial state, by power iteration:
 * lam_c = rho(A^-1 C) (1/s) and lam_k = sqrt(rho(A^-1 K)) (rad/s), where A is the inertia
 * (inertialess: C itself, and lam_c = 0), C the derivative of the smooth laws' forces and
 * the dampers, K the joint springs. */
static void stiffness(ulSim* s, double* lam_c, double* lam_k) {
  const int n = s->n, nq = s->nq;
  ulChain* ch = &s->wch;
  ul_chain_kinematics(&s->p, 0.0, s->y, s->inertia ? s->y + nq : s->qd_now, ch);
  double A[UL_MAX_LINKS][3][3];
  for (int i = 0; i < n; ++i) {
    smooth_jacobian_at_r(s, ch, i, s->wD[i]);
    if (s->inertia) {
      ul_spatial_inertia(ch->m, ch->J, ch->d[i], A[i]);
    } else {
      memcpy(A[i], s->wD[i], sizeof A[i]);
    }
  }
  ul_chain_factor(ch, (const double (*)[3][3])A, s->inertia ? NULL : s->p.damping, &s->wfac);
  *lam_c = *lam_k = 0.0;
  if (!ul_chain_factor_ok(&s->wfac)) return;
  for (int op = s->inertia ? 0 : 1; op < 2; ++op) {
    double x[UL_MAX_Q], lam = 0.0;
    for (int i = 0; i < nq; ++i) x[i] = 1.0 + 0.1 * i;
    for (int it = 0; it < 40; ++it) {
      double tw[UL_MAX_LINKS][3], load[UL_MAX_LINKS][3], tau[UL_MAX_LINKS];
      ul_chain_twists(ch, x, 0.0, tw);
      for (int i = 0; i < n; ++i) {
        for (int r = 0; r < 3; ++r) {
          load[i][r] = (op == 0) ? s->wD[i][r][0] * tw[i][0] + s->wD[i][r][1] * tw[i][1] +
                                       s->wD[i][r][2] * tw[i][2]
                                 : 0.0;
        }
      }
      for (int j = 0; j < n - 1; ++j) {
        const double psi = x[2 + j] - ((j + 1 < n - 1) ? x[3 + j] : 0.0);
        tau[j] = ((op == 0) ? s->p.damping[j] : s->p.stiffness[j]) * psi;
      }
      ul_chain_solve(ch, &s->wfac, (const double (*)[3])load, tau, 0.0, 0, &s->sol2);
      double y[UL_MAX_Q], nx = 0.0, ny = 0.0;
      ul_chain_to_q(ch, &s->sol2, s->sol2.root_lin, 0, y);
      for (int i = 0; i < nq; ++i) {
        nx += x[i] * x[i];
        ny += y[i] * y[i];
      }
      if (!(ny > 0.0) || !isfinite(ny)) break;
      lam = sqrt(ny / nx);
      for (int i = 0; i < nq; ++i) x[i] = y[i] / sqrt(ny);
    }
    if (op == 0) {
      *lam_c = lam;
    } else {
      *lam_k = s->inertia ? sqrt(lam) : lam; /* inertialess: a relaxation rate */
    }
  }
}

/* run.integrator = auto: explicit Dormand-Prince unless the body has a fast *decaying*
 * mode: an implicit method steps over a mode that dies out (heavy joint damping, stiff
 * drag) but gains nothing on a lightly damped fast oscillation, which has to be followed
 * step by step either way, and which an L-stable method would damp. So: implicit when the
 * fastest damping rate lam_c would hold explicit steps (stability limit about 3.3 / lam)
 * below 1/400 of a cycle: the exact-Jacobian Rosenbrock method for small bodies, the O(N)
 * W-method for large ones. The regularised friction (always RODAS4) and the inertialess
 * model are always stiff. ROS34PW2 with the chain's W (no position derivatives of the drag)
 * is not used for small viscous bodies although it is cheaper there: its embedded estimate
 * misses its error at rtol 1e-8 (celegans_d 3.8e-4, a figure-8 point 7.1e-4 against the
 * rtol 1e-10 reference; tests/core/test_contract.c, README "Accuracy contract"). */
/* auto's explicit method: DOP853 where the motion is smooth (viscous: at run.rtol it is
 * about ten times more accurate than DOPRI5 and needs up to half the evaluations on the
 * contract's box points; base_viscous 95,149 against 94,489); DOPRI5 with the exact Coulomb
 * law, whose events are located on the step's cubic Hermite interpolant, coarse on DOP853's
 * long steps: there DOP853 saves only 7-12% of the evaluations and is less accurate (speed
 * against rtol 1e-11: base_dry 5.0e-8 against 3.8e-10, corn snake 3.0e-6 against 8.7e-7). */
static ulIntegrator explicit_method(const ulParams* p) {
  return p->env == UL_ENV_VISCOUS ? UL_INTEGRATOR_DOP853 : UL_INTEGRATOR_DOPRI5;
}

static ulIntegrator choose_method(ulSim* s) {
  const ulParams* p = &s->p;
  if (p->integrator != UL_INTEGRATOR_AUTO) return p->integrator;
  const ulIntegrator implicit = (s->n <= 10) ? UL_INTEGRATOR_RODAS4 : UL_INTEGRATOR_ROS34PW2;
  if (!s->inertia) return implicit;
  /* the tanh law's force turns with the link on the scale friction_eps: a W without the
     position derivatives (ROS34PW2's) cuts its steps to microseconds on a 3-link body */
  if (ul_env_tanh(p)) return UL_INTEGRATOR_RODAS4;
  double lam_c, lam_k;
  stiffness(s, &lam_c, &lam_k);
  const double period = 2.0 * UL_PI / p->omega;
  return (3.3 / fmax(lam_c, 1e-300) >= period / 400.0) ? explicit_method(p) : implicit;
}

/* ---- making and running ------------------------------------------------------------------ */

/* forced: the method to run (the trial of auto's choice, below), UL_INTEGRATOR_AUTO for
   the usual choice */
static ulSim* sim_make(const ulParams* p, ulIntegrator forced, char* err, size_t err_sz);

/* auto's implicit choice tried against the explicit method: RODAS4 and DOPRI5 each run the
 * trial interval, DOPRI5 within the f-evaluations
 * RODAS4 took (its step budget); the cheaper one runs. Lightly damped fast joint modes, as
 * in the C. elegans rows, must be followed step by step by either method, and there
 * DOPRI5's evaluations are 2-3x fewer (celegans_d: 0.46 M against 1.14 M per second);
 * where the damped mode is stiff, DOPRI5 meets its stability limit and exhausts the
 * budget. The trial covers a quarter cycle (at most a tenth of the run) from the initial
 * state. The choice depends on the inputs only, and the run restarts from t = 0, so a
 * result is that of the chosen method run alone. */
static ulIntegrator trial_method(const ulParams* p) {
  const double t1 = fmin(0.25 * 2.0 * UL_PI / p->omega, 0.1 * p->t_end);
  char err[8];
  ulIntegrator pick = UL_INTEGRATOR_RODAS4;
  ulSim* a = sim_make(p, UL_INTEGRATOR_RODAS4, err, sizeof err);
  if (!a) return pick;
  if (ul_sim_advance(a, t1, err, sizeof err) == UL_OK) {
    const long fa = a->w.stats.fevals;
    const ulIntegrator ex = explicit_method(p);
    ulSim* b = sim_make(p, ex, err, sizeof err);
    if (b) {
      /* evaluations per step (FSAL): six (DOPRI5), twelve (DOP853) */
      b->w.max_steps = fa / (ex == UL_INTEGRATOR_DOP853 ? 12 : 6) + 1;
      if (ul_sim_advance(b, t1, err, sizeof err) == UL_OK && b->w.stats.fevals <= fa) {
        pick = ex;
      }
      ul_sim_free(b);
    }
  }
  ul_sim_free(a);
  return pick;
}

/* auto's RODAS4 under the tanh law: the ledger is left out of the error norm and the state
 * alone sets the step. There the ledger's embedded estimate held 88% of base_dry's steps
 * (an error norm instrumented to count the component that limits each step, not kept),
 * while its actual error follows the state's: with the ledger left out base_dry takes
 * 11,699 steps instead of 19,456 at the same residual (3.3e-7) and the corn snake 8,218
 * instead of 15,711; the contract's tanh points stay within it (worst 3.2e-5, corn snake,
 * against 1.6e-5: `build/test_contract 8 1 0 test_tanh_points`). The ledger's integrands
 * (actuator, friction and damper power) are functions of the state whose sharp features (a
 * velocity through the width friction_eps) are the state's own, which the state's error
 * control resolves.
 * The explicit methods are held by the state (the same count). With the exact law the
 * ledger holds some RODAS4 runs too (a figure-4 short dry body, L 0.05 m, k 0.5, b 1: 53%),
 * but leaving it out there saves little (10,269 -> 8,791 steps at rtol 1e-6) and raises the
 * residual (1.9e-8 -> 3.1e-7): their norm keeps it. */
static int method_ledger_free(const ulParams* p, ulIntegrator method) {
  return p->integrator == UL_INTEGRATOR_AUTO && method == UL_INTEGRATOR_RODAS4 && ul_env_tanh(p);
}

/* The integrator runs method with the settings that go with it under p (ul/ode.h). */
void ul_integrator_set_method(ulIntegratorState* w, const ulParams* p, ulIntegrator method) {
  w->method = w->stats.method = method;
  w->rtol = ul_method_rtol(p, method);
  w->ledger_free = method_ledger_free(p, method);
}

/* The integrator's settings for a body of p in the native model's state layout (ul/ode.h,
 * ul_integrator_setup_body). */
void ul_integrator_setup_body(ulIntegratorState* w, const ulParams* p, int inertia) {
  const int n = p->nlink, nq = n + 1, ny = (inertia ? 2 * nq : nq) + 3;
  const double l = p->length / n;
  const double e_scale = ul_energy_scale(p);
  const double period = 2.0 * UL_PI / p->omega;
  const double v_scale = p->length * p->omega * fabs(p->amplitude);
  /* integrator: absolute tolerances in natural scales (link length, 1 rad, l omega, omega,
     the energy of one cycle); relative ones against the body's own scales: positions u
     against L (where the body is does not matter, only how far it went), angles against
     1 rad, velocities against L omega a and omega a (so that a velocity passing through 0
     is not held to a relative accuracy it does not need) */
  ul_integrator_init(w);
  w->rtol = p->rtol;
  const double eps_v = ul_env_velocity_scale(p);
  for (int i = 0; i < nq; ++i) {
    const double pos = (i < 2) ? l : 1.0, vel = (i < 2) ? l * p->omega : p->omega;
    w->atol[i] = p->atol * pos;
    w->scale[i] = (i < 2) ? -p->length : 1.0;
    w->scale[nq + i] = ((i < 2) ? p->length : 1.0) * p->omega * fabs(p->amplitude);
    w->fd_scale[i] = pos;
    /* regularised friction turns with a link's angle too: the link's velocity components
       in its own frame rotate with it, d(vt, vn)/d theta = (vn, -vt), so the force varies
       over an angle of friction_eps / v for link points moving at v ~ L omega a. A
       difference over the 1 rad scale there leaves the angles' Jacobian columns wrong by
       about their own relative size, which RODAS4 (not a W-method) pays for with steps:
       base_dry with the tanh law took 2.4 times as many (README, "Speed") */
    if (i >= 2 && eps_v > 0.0 && v_scale > 0.0) w->fd_scale[i] = fmin(pos, eps_v / v_scale);
    if (inertia) {
      w->atol[nq + i] = p->atol * vel;
      w->rate_of[nq + i] = i + 1; /* qd_i = d q_i / dt */
      /* regularised friction varies on the scale friction_eps (m/s; per unit link length
         for angular rates): finite differences must resolve it */
      const double ev = (i < 2) ? eps_v : eps_v / l;
      w->fd_scale[nq + i] = (eps_v > 0.0) ? fmin(vel, ev) : vel;
    }
  }
  /* In a viscous medium every velocity relaxes: RFT drag with the smaller coefficient c_min
     per unit length on a body of mass M / L per unit length takes the kinetic energy down at
     the rate 2 c_min L / M at least (the joint dampers only add to that). An error in a rate
     then moves its coordinate by about the error times M / (c_min L) before it has died
     out, and it is measured by that (integrate.c, comp_tol): on micro-scale bodies
     (C. elegans: 8e-5 s) the stiff joint modes' rates no longer hold the step to their own
     relative accuracy, which they do not need; on the paper's box (>= 1.4 s) nothing
     changes. Dry friction does not relax a sliding velocity: no such measure there. */
  if (inertia && p->env != UL_ENV_DRY) {
    const double c_min = fmin(p->c_t, p->c_n);
    if (c_min > 0.0) w->rate_tau = p->mass / (p->length * c_min);
  }
  /* the model is translation invariant: nothing depends on (u1, u2) themselves */
  w->fd_skip[0] = w->fd_skip[1] = 1;
  for (int i = ny - 3; i < ny; ++i) {
    w->atol[i] = p->atol * e_scale;
    w->fd_scale[i] = e_scale;
  }
  w->fd_time_scale = period;
  if (eps_v > 0.0) {
    w->fd_time_scale = fmin(period, eps_v / (l * fabs(p->amplitude) * p->omega * p->omega));
  }
  w->fd_central = !inertia;
  w->h = 1e-3 * period;
  w->h_max = period / 8.0;
  w->h_min = 1e-14 * period;
  w->max_steps = p->max_steps;
}

double ul_coulomb_rest_speed(const ulParams* p, double rtol) {
  const double v_scale = p->length * p->omega * fabs(p->amplitude);
  return 2.0 * (rtol * v_scale + p->atol * (p->length / p->nlink) * p->omega);
}

ulSim* ul_sim_make(const ulParams* p, char* err, size_t err_sz) {
  return sim_make(p, UL_INTEGRATOR_AUTO, err, err_sz);
}

static ulSim* sim_make(const ulParams* p, ulIntegrator forced, char* err, size_t err_sz) {
  if (ul_params_validate(p, err, err_sz) != UL_OK) return NULL;
  ulSim* s = (ulSim*)calloc(1, sizeof *s);
  if (!s) {
    ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory making a simulation");
    return NULL;
  }
  s->p = *p;
  const int n = p->nlink, nq = n + 1;
  s->n = n;
  s->nq = nq;
  s->inertia = p->inertia;
  s->coulomb = p->inertia && ul_env_coulomb(p);
  s->ny = (s->inertia ? 2 * nq : nq) + 3;
  const double m = p->mass / n;

  /* friction components of the exact Coulomb law */
  if (s->coulomb) {
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < 2; ++k) {
        const double mu = k ? p->mu_n : p->mu_t;
        if (!(mu > 0.0)) continue;
        s->cl[s->nc] = i;
        s->ck[s->nc] = k;
        s->cbound[s->nc] = mu * m * p->gravity;
        s->sigma[s->nc] = 1;
        s->nc++;
      }
    }
    const size_t nc = (size_t)(s->nc > 0 ? s->nc : 1);
    s->xc = (double*)calloc(nc * (size_t)nq, sizeof(double));
    s->yc = (double*)calloc(nc * (size_t)nq, sizeof(double));
    s->wxc = (double*)calloc(nc * (size_t)nq, sizeof(double));
    s->wda = (double*)calloc(nc * nc, sizeof(double));
    s->lamc = (double*)calloc(nc, sizeof(double));
    s->da = (double*)calloc(nc * nc, sizeof(double));
    s->sa = (double*)calloc(nc * nc, sizeof(double));
    s->work = (double*)calloc(nc * nc, sizeof(double));
    if (!s->xc || !s->yc || !s->wxc || !s->wda || !s->lamc || !s->da || !s->sa || !s->work) {
      ul_sim_free(s);
      ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory making a simulation");
      return NULL;
    }
  }

  /* Initial state: straight (or as [initial] says) along the heading, COM at the origin,
     free coordinates at rest; link N moves at its prescribed rate. */
  double th[UL_MAX_LINKS], u[2] = {0.0, 0.0}, com[2];
  for (int i = 0; i < n - 1; ++i) th[i] = p->phase + p->init_theta[i];
  ul_drive(p, 0.0, &th[n - 1], NULL, NULL);
  ul_body_com(p, u, th, com);
  s->y[0] = -com[0];
  s->y[1] = -com[1];
  for (int i = 0; i < n - 1; ++i) s->y[2 + i] = th[i];
  s->t = 0.0;
  s->e_scale = ul_energy_scale(p);
  s->v_tol = ul_coulomb_rest_speed(p, p->rtol);

  ul_integrator_setup_body(&s->w, p, s->inertia);

  ulOde* o = &s->ode;
  o->n = s->ny;
  o->n_int = 3;
  o->ctx = s;
  o->f = s->inertia ? rhs_inertia : rhs_inertialess;
  o->w_prepare = w_prepare;
  o->w_solve = w_solve;
  o->accepted = accepted;
  if (s->coulomb && s->nc > 0) {
    o->event_find = event_find;
    o->event_apply = event_apply;
  }

  if (!s->inertia) {
    double lam;
    if (inertialess_velocity(s, 0.0, s->y, s->qd_now, &lam) != UL_OK) {
      ul_sim_free(s);
      ul_fail(UL_ERR_NUMERIC, err, err_sz, "singular drag balance in the initial state");
      return NULL;
    }
  }
  const ulIntegrator method = (forced != UL_INTEGRATOR_AUTO) ? forced : choose_method(s);
  /* the trial: auto's RODAS4 for a body with a fast decaying mode (not the tanh law, which
     is always stiff, nor the inertialess model) */
  /* (decided by the first ul_sim_advance, so that making a simulation stays cheap) */
  s->trial_pending = forced == UL_INTEGRATOR_AUTO && p->integrator == UL_INTEGRATOR_AUTO &&
                     method == UL_INTEGRATOR_RODAS4 && s->inertia && !ul_env_tanh(p);
  ul_integrator_set_method(&s->w, p, method);
  /* the initial mode: every component at rest is decided by the box QP */
  if (o->event_find) {
    s->rc_valid = 0;
    ul_chain_kinematics(p, 0.0, s->y, s->y + nq, &s->ch);
    signed char in[NC_MAX];
    for (int c = 0; c < s->nc; ++c) {
      const double v = comp_vel(&s->ch, s->cl[c], s->ck[c]);
      in[c] = fabs(v) <= s->v_tol;
      s->sigma[c] = (signed char)(v >= 0.0 ? 1 : -1);
    }
    if (mode_decide(s, 0.0, s->y, in, -1, NULL, err, err_sz) != UL_OK) {
      ul_sim_free(s);
      return NULL;
    }
  }
  double tk, ve;
  ul_energy_parts(p, 0.0, s->y, s->inertia ? s->y + nq : s->qd_now, &tk, &ve);
  s->u0 = s->inertia ? tk + ve : ve; /* inertialess: no kinetic energy */
  return s;
}

void ul_sim_free(ulSim* s) {
  if (!s) return;
  ul_integrator_destroy(&s->w);
  free(s->xc);
  free(s->yc);
  free(s->wxc);
  free(s->wda);
  free(s->lamc);
  free(s->da);
  free(s->sa);
  free(s->work);
  free(s);
}

ulStatus ul_sim_advance(ulSim* s, double t_target, char* err, size_t err_sz) {
  if (!(t_target >= s->t)) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "cannot advance backwards from t = %g to %g s", s->t,
                   t_target);
  }
  if (s->trial_pending) {
    s->trial_pending = 0;
    const ulIntegrator pick = s->t == 0.0 ? trial_method(&s->p) : UL_INTEGRATOR_RODAS4;
    if (pick != UL_INTEGRATOR_RODAS4) ul_integrator_set_method(&s->w, &s->p, pick); /* RODAS4's settings do not apply */
  }
  double t = s->t;
  ulStatus st = ul_integrate(&s->w, &s->ode, &t, s->y, t_target, err, err_sz);
  s->t = t;
  return st;
}

double ul_sim_time(const ulSim* s) { return s->t; }

const ulRunStats* ul_sim_stats(const ulSim* s) { return &s->w.stats; }

void ul_sim_state(const ulSim* s, double* q, double* qd) {
  memcpy(q, s->y, sizeof(double) * s->nq);
  memcpy(qd, s->inertia ? s->y + s->nq : s->qd_now, sizeof(double) * s->nq);
}

void ul_sim_sample(const ulSim* s, ulSample* out) {
  const ulParams* p = &s->p;
  const int n = p->nlink, nq = s->nq;
  const double* qd = s->inertia ? s->y + nq : s->qd_now;
  const double* led = s->y + (s->inertia ? 2 * nq : nq);
  memset(out, 0, sizeof *out);
  out->t = s->t;
  out->u[0] = s->y[0];
  out->u[1] = s->y[1];
  for (int i = 0; i < n - 1; ++i) out->theta[i] = s->y[2 + i];
  ul_drive(p, s->t, &out->theta[n - 1], NULL, NULL);
  ul_body_com(p, out->u, out->theta, out->com);
  out->work = led[0];
  out->diss_friction = led[1];
  out->diss_damping = led[2];
  double tk, ve;
  ul_energy_parts(p, s->t, s->y, qd, &tk, &ve);
  out->energy = s->inertia ? tk + ve : ve;
  out->events = s->events;
  for (int c = 0; c < s->nc; ++c) {
    out->stick_time[s->cl[c]][s->ck[c]] = s->stick_time[c];
    out->stuck[s->cl[c]][s->ck[c]] = (unsigned char)s->stuck[c];
  }
}

ulStatus ul_sim_w_prepare(ulSim* s, double t, const double* y, double hg) {
  if (!s->inertia) return UL_ERR_ARG;
  return w_prepare(s, t, y, NULL, hg);
}

ulStatus ul_sim_w_solve(ulSim* s, double* x) { return w_solve(s, x); }

const ulOde* ul_sim_ode(ulSim* s) { return &s->ode; }

double* ul_sim_y(ulSim* s) { return s->y; }

void ul_sim_set_probe(ulSim* s, const double (*f)[2]) {
  s->have_probe = 0;
  for (int i = 0; i < s->n; ++i) {
    s->probe[i][0] = f ? f[i][0] : 0.0;
    s->probe[i][1] = f ? f[i][1] : 0.0;
    if (s->probe[i][0] != 0.0 || s->probe[i][1] != 0.0) s->have_probe = 1;
  }
  s->w.have_f0 = 0; /* f changed */
  s->ev_valid = 0;
  s->rc_valid = 0;
}

ulStatus ul_sim_decide_mode(ulSim* s, char* err, size_t err_sz) {
  if (!s->coulomb || s->nc == 0) return UL_OK;
  s->rc_valid = 0;
  ul_chain_kinematics(&s->p, s->t, s->y, s->y + s->nq, &s->ch);
  signed char in[NC_MAX];
  for (int c = 0; c < s->nc; ++c) {
    const double v = comp_vel(&s->ch, s->cl[c], s->ck[c]);
    in[c] = s->stuck[c] || fabs(v) <= s->v_tol;
    if (!s->stuck[c] && fabs(v) > s->v_tol) s->sigma[c] = (signed char)(v >= 0.0 ? 1 : -1);
  }
  s->ev_valid = 0;
  s->w.have_f0 = 0;
  return mode_decide(s, s->t, s->y, in, -1, NULL, err, err_sz);
}

/* auto's RODAS4 in a viscous medium runs at rtol / 10: at run.rtol there its global error
   reaches 5.5e-4 of a slow body's speed (tests/core/test_contract.c, box 29: L 0.057 m,
   b 0.9; 6e-5 on box 33), where its embedded third-order estimate under-reads the error
   that the neutral translation accumulates; at rtol / 10, 3.5e-5 and 4e-6.
   And under the tanh law at 100 rtol (times the viscous 1/10 in a hybrid medium): at
   run.rtol its error is ~1e-7 of the metrics where the other methods' is ~1e-5, and at
   100 run.rtol (1e-6 by default) it is at most 1.6e-5 (corn snake) and the residual
   3.3e-7 (base_dry) on the contract's tanh points (`build/test_contract 8 1 0
   test_tanh_points` at commit 8a6f99a; with 1e-10 instead of 0, RODAS4 runs at 1e-8 as
   before), so run.rtol asks every method for about the same accuracy; base_dry with the
   tanh law takes 19,456 steps instead of 44,003 (and fewer since the ledger left the
   norm there: method_ledger_free). */
double ul_method_rtol(const ulParams* p, ulIntegrator method) {
  double rtol = p->rtol;
  if (p->integrator == UL_INTEGRATOR_AUTO && method == UL_INTEGRATOR_RODAS4) {
    if (p->env != UL_ENV_DRY) rtol *= 0.1;
    if (ul_env_tanh(p)) rtol *= 100.0;
  }
  return rtol;
}
