/* Private declarations shared by the core's .c files. */
#ifndef UL_CORE_INTERNAL_H
#define UL_CORE_INTERNAL_H

#include <stdarg.h>
#include <stddef.h>

#include "ul/core.h"

#define UL_PARAMS_COOKIE 0x756c6162 /* "ulab" */


/* Size of the integrated vector for N links: q, qd (N+1 each) and the ledger
 * (work, friction dissipation, damping dissipation). */
#define UL_LEDGER_N 3
#define UL_MAX_Y (2 * UL_MAX_Q + UL_LEDGER_N)

/* Right-hand side of y' = f(t, y); returns UL_OK or UL_ERR_NUMERIC. */
typedef ulStatus (*ulRhsFn)(double t, const double* y, double* ydot, void* ctx);

/* Error-controlled integrator workspace (no allocation: fixed-size arrays). */
typedef struct ulIntegratorWork {
  ulIntegrator method;
  int n;                  /* length of y */
  int n_stiff;            /* leading entries of y whose Jacobian columns are computed */
  int first_increment;    /* entries from here on (the ledger) are accumulated integrals: their
                             error is measured against the step's increment, not their size */
  double rtol;
  double atol[UL_MAX_Y];  /* absolute tolerance per component */
  double fd_scale[UL_MAX_Y]; /* magnitude used for finite-difference increments */
  int fd_skip[UL_MAX_Y];  /* 1: f does not depend on this component (its Jacobian column is 0) */
  double fd_time_scale;   /* time scale of the explicit time dependence, s (finite differences) */
  double h;               /* next step size to try, s */
  double h_max;           /* largest step allowed, s */
  double h_min;           /* step underflow threshold, s */
  long max_steps;
  int have_fsal;          /* dopri5: fsal holds f(t, y) */
  int jac_valid;          /* rodas4: jac_f0, jac_dfdt, jac_j belong to the current (t, y), so a
                             step retried after a rejection reuses them */
  double jac_f0[UL_MAX_Y];   /* f(t, y) */
  double jac_dfdt[UL_MAX_Y]; /* df/dt at (t, y) */
  double jac_j[UL_MAX_Y][UL_MAX_Y]; /* df/dy at (t, y) (first n_stiff columns) */
  double fsal[UL_MAX_Y];
  ulRunStats stats;
} ulIntegratorWork;

/* Integrates y from *t to exactly t_end. check(t, y, ctx) runs after every
 * accepted step (blow-up detection) and may return UL_ERR_NUMERIC. */
ulStatus ul_integrate(ulIntegratorWork* w, ulRhsFn f, ulStatus (*check)(double, const double*, void*, char*, size_t),
                      void* ctx, double* t, double* y, double t_end, char* err, size_t err_sz);

#endif
