/* Status codes and enum names of the core library. */
#include "ul/core.h"

const char* ul_status_str(ulStatus s) {
  switch (s) {
    case UL_OK: return "ok";
    case UL_ERR_ARG: return "bad argument";
    case UL_ERR_IO: return "i/o error";
    case UL_ERR_PARSE: return "parse error";
    case UL_ERR_RANGE: return "value out of range";
    case UL_ERR_NOMEM: return "out of memory";
    case UL_ERR_NUMERIC: return "numeric failure";
    case UL_ERR_BACKEND: return "engine failure";
    default: return "unknown status";
  }
}

const char* ul_env_name(ulEnvKind e) {
  static const char* const names[UL_ENV_COUNT] = {"dry", "viscous", "hybrid"};
  return (e >= 0 && e < UL_ENV_COUNT) ? names[e] : "?";
}

const char* ul_protocol_name(ulProtocol p) {
  static const char* const names[UL_PROTOCOL_COUNT] = {"window", "periodic"};
  return (p >= 0 && p < UL_PROTOCOL_COUNT) ? names[p] : "?";
}

const char* ul_integrator_name(ulIntegrator i) {
  static const char* const names[UL_INTEGRATOR_COUNT] = {"rodas4", "dopri5", "ros34pw2", "auto", "dop853"};
  return (i >= 0 && i < UL_INTEGRATOR_COUNT) ? names[i] : "?";
}

const char* ul_friction_law_name(ulFrictionLaw f) {
  static const char* const names[UL_FRICTION_LAW_COUNT] = {"coulomb", "tanh"};
  return (f >= 0 && f < UL_FRICTION_LAW_COUNT) ? names[f] : "?";
}

const char* ul_mode_name(ulMode m) {
  static const char* const names[UL_MODE_COUNT] = {"undulation", "reversed"};
  return (m >= 0 && m < UL_MODE_COUNT) ? names[m] : "?";
}
