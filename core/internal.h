/* Private declarations shared by the core's .c files. */
#ifndef UL_CORE_INTERNAL_H
#define UL_CORE_INTERNAL_H

#include <stdarg.h>
#include <stddef.h>

#include "ul/core.h"
#include "ul/ode.h"

#define UL_PARAMS_COOKIE 0x756c6162 /* "ulab" */

/* ---- the link chain (chain.c) ------------------------------------------------------ */

/* Kinematics of one state: angles, points and velocities, everything the recursion and
 * the force laws need. Positions are relative to R = P_{N-1} (the driven link's joint
 * point); velocities are absolute. 0-based links i = 0..n-1, the driven link last. */
typedef struct ulChain {
  int n;                              /* links */
  double l, m, J;                     /* link length m, mass kg, central inertia kg m^2 */
  double th[UL_MAX_LINKS];            /* absolute angles, rad */
  double thd[UL_MAX_LINKS];           /* rates, rad/s */
  double thdd_drive;                  /* prescribed angular acceleration of the driven link */
  double c[UL_MAX_LINKS], s[UL_MAX_LINKS]; /* cos, sin of th */
  double P[UL_MAX_LINKS + 1][2];      /* joint points P_0..P_N relative to R, m */
  double Pd[UL_MAX_LINKS + 1][2];     /* their velocities, m/s */
  double d[UL_MAX_LINKS][2];          /* link centres relative to R, m */
  double vc[UL_MAX_LINKS][2];         /* link-centre velocities, m/s */
  double R[2];                        /* R in world coordinates, m */
} ulChain;

/* The inward pass of the articulated-body recursion over one operator. */
typedef struct ulChainFactor {
  int n;
  double U[UL_MAX_LINKS][3];      /* IA_j s_j per joint */
  double D[UL_MAX_LINKS];         /* s_j^T IA_j s_j + d_j */
  double IAr[3][3];               /* articulated inertia of the whole chain at the root */
  double root_inv[2][2];          /* inverse of its translational block */
  double root_det;
} ulChainFactor;

/* A solution: the links' spatial accelerations (or velocities) at R, the joint rates and
 * the moment the root needs (the actuator torque lambda). */
typedef struct ulChainSol {
  double a[UL_MAX_LINKS][3];
  double psi[UL_MAX_LINKS];   /* joint j: d/dt (theta_j - theta_{j+1}) (or its rate) */
  double root_lin[2];         /* linear part of the root's spatial vector at R */
  double lambda;              /* N m */
} ulChainSol;

void ul_chain_kinematics(const ulParams* p, double t, const double* q, const double* qd,
                         ulChain* ch);
void ul_spatial_at(const double ac[3][3], const double d[2], double out[3][3]);
void ul_spatial_inertia(double m, double J, const double d[2], double out[3][3]);
/* Factors the operator sum_i J_i^T A_i J_i + sum_j dj_j e_j e_j^T (A at R; dj may be NULL). */
void ul_chain_factor(const ulChain* ch, const double (*A)[3][3], const double* dj,
                     ulChainFactor* f);
int ul_chain_factor_ok(const ulChainFactor* f); /* 1 if every pivot is positive and finite */
/* Solves the linear system of factor f for link loads (spatial forces at R, n rows), joint
 * torques tau (n-1; NULL = 0) and the prescribed root rate. first: the loads and torques of
 * links and joints below it are zero (a load on one link: its index; 0 in general). */
void ul_chain_solve(const ulChain* ch, const ulChainFactor* f, const double (*load)[3],
                    const double* tau, double root_rate, int first, ulChainSol* out);
/* The equations of motion: factors A (no joint terms) into f and solves, in one inward
 * pass, for the loads, torques, root rate and the velocity-product terms cj (n-1 rows). */
void ul_chain_forward(const ulChain* ch, const double (*A)[3][3], const double (*load)[3],
                      const double* tau, double root_rate, const double (*cj)[3],
                      ulChainFactor* f, ulChainSol* out);
/* The solution in the coordinates of eq 2.5: x = (u1, u2, theta_1 .. theta_{N-1}) rates
 * (or accelerations: with_centripetal adds the theta'^2 terms, root_point is then the
 * classical acceleration of P_{N-1}). */
void ul_chain_to_q(const ulChain* ch, const ulChainSol* sol, const double root_point[2],
                   int with_centripetal, double* x);
/* Twists at R of every link for the generalised velocity x (N+1 entries) with the driven
 * link at rate xn (linear: no drive unless xn != 0). */
void ul_chain_twists(const ulChain* ch, const double* x, double xn, double (*tw)[3]);
/* Link loads that represent the generalised force g of eq 2.5 coordinates. */
void ul_chain_load_q(const ulChain* ch, const double* g, double (*load)[3]);
void ul_chain_centre_twist(const ulChain* ch, int i, double out[3]);

/* ---- resistance laws (friction.c) -------------------------------------------------- */

/* One law of the ground or the medium acting on a link, in the link's own frame:
 * velocity (vt, vn, w) of the centre and the rotation, force (ft, fn, tau). */
typedef struct ulLaw {
  const char* name;     /* "coulomb", "tanh", "viscous" */
  int set_valued;       /* 1: integrated event by event (the exact Coulomb law) */
  int dry;              /* 1: acts with the normal load m g at the midpoint */
  void (*force)(const ulParams* p, double m, double l, const double v[3], double f[3]);
  /* df/dv (3x3, link frame); NULL: the law's force does not depend smoothly on v */
  void (*jacobian)(const ulParams* p, double m, double l, const double v[3], double j[3][3]);
  /* power to tow the straight body along its axis at speed |v| (eqs 2.17-2.18), W */
  double (*tow_power)(const ulParams* p, double v);
  /* velocity scale on which the force varies, m/s (finite differences); 0 = none */
  double (*velocity_scale)(const ulParams* p);
} ulLaw;

/* The laws of p's environment (dry law and/or viscous drag), at most 2. */
int ul_env_laws(const ulParams* p, const ulLaw** laws);
/* Sum of the smooth laws' forces and of their Jacobians (set-valued laws skipped). */
void ul_link_smooth_force(const ulParams* p, double m, double l, const double v[3], double f[3]);
void ul_link_smooth_jacobian(const ulParams* p, double m, double l, const double v[3],
                             double j[3][3]);
/* 1 if p's dry friction uses the exact (set-valued) Coulomb law. */
int ul_env_coulomb(const ulParams* p);
/* 1 if p's dry friction uses the regularised tanh law. */
int ul_env_tanh(const ulParams* p);
/* Energy to tow the straight body along its axis at speed v for dt, summed over the laws (J). */
double ul_tow_energy(const ulParams* p, double v, double dt);
/* Smallest velocity scale of the environment's smooth laws (m/s); 0 if none varies. */
double ul_env_velocity_scale(const ulParams* p);

/* ---- equations of motion (physics.c) ------------------------------------------------- */

/* Forward dynamics of the chain in state ch (from ul_chain_kinematics) under the link
 * forces fext (per link: fx, fy in the world frame at the centre, moment about it):
 * builds and factors the inertia operator into fac, solves, and writes the accelerations
 * qdd (N+1, eq 2.5 coordinates), the actuator torque and the solution. Nullable: sol. */
ulStatus ul_forward(const ulParams* p, const ulChain* ch, const double (*fext)[3], ulChainFactor* fac,
                    ulChainSol* sol, double* qdd, double* lambda);
/* Joint torques of the springs and dampers on psi_j = theta_j - theta_{j+1}. */
void ul_joint_torques(const ulParams* p, const ulChain* ch, double* tau);
/* Power dissipated by the dampers, W. */
double ul_damping_power(const ulParams* p, const ulChain* ch);

/* ---- integrators (integrate.c) and the dense helpers of the exact Coulomb law
 * (contact.c): public, in ul/ode.h ----------------------------------------------------- */

/* Test hooks (sim.c): a constant force at each link centre (world frame, N; its work counts
 * as actuator work; NULL clears it), and a new stick/slip decision for the current state
 * (after the probe changed). */
void ul_sim_set_probe(ulSim* s, const double (*f)[2]);
ulStatus ul_sim_decide_mode(ulSim* s, char* err, size_t err_sz);
/* The simulation's problem and state vector (tests; sim.c). */
const ulOde* ul_sim_ode(ulSim* s);
double* ul_sim_y(ulSim* s);

#endif
