// admittance_bench.compliant_env: a time-varying compliant environment as a MuJoCo engine plugin.
//
// Capabilities: passive force (mjPLUGIN_PASSIVE) and sensor (mjPLUGIN_SENSOR). The plugin is
// stateless (nstate = 0): every output is a function of the time, positions and velocities in
// mjData and of the config attributes, so mujoco.batch and mujoco.rollout reproduce an mj_step loop
// bit for bit. plugin_data holds only the parsed config, rebuilt from the attributes by init/copy.
//
// Law (unilateral Kelvin-Voigt along the surface normal), see admittance_bench/plugin/README.md:
//   n      outward unit normal of the surface = z-axis of the `surface` site (world frame)
//   u = -n interaction direction (into the environment)
//   delta  = n . (p_surface - p_site)                 penetration [m], > 0 inside
//   ddelta = n . (v_surface - v_site)                 penetration rate [m/s] (normal rotation neglected)
//   f      = -(K(t) delta + C(t) ddelta)  if delta > 0, else 0   force on the hand along u [N]
//            (clamp="true", the default: f = min(f, 0), the environment never pulls)
//   v_t    = (v_site - v_surface) - n (n . (v_site - v_surface))   tangential slip velocity [m/s]
//   F_t    = -c_v v_t - mu |f| v_t / max(|v_t|, v_slip)  if delta > 0, else 0
//            tangential friction on the hand [N]: viscous, and Coulomb regularized below v_slip
//   F      = f u + F_t = -f n + F_t, applied to the site's body at the site point (mj_applyFT
//            into qfrc_passive), and -F to the surface's body when it has degrees of freedom.
// Discrete form (paper eq. (4)), explicit Euler at period T of C x' + K x = -f with x = delta:
//   x_{k+1} = A_e(k) x_k + B_e(k) f_k,  A_e = 1 - T K / C,  B_e = -T / C.
//
// Profiles of K(t), C(t): constant, sinusoid, piecewise (zero-order hold), paper (eq. (76) sampled
// at `period`), step (base values, and step_stiffness/step_damping at the samples kT in
// [step_start, step_end)), random_walk (K = stiffness exp(w_K), C = damping exp(w_C), w a walk
// reflected at +-walk_bound, one uniform increment in [-walk_step, walk_step] per sample, seeded,
// precomputed at init over `horizon` from the attributes alone, held after it).
//
// Sensor output (dimension 8): [f [N], delta [m], K [N/m], C [N s/m], ddelta [m/s], F_t (3) [N]].

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#define PLUGIN_NAME "admittance_bench.compliant_env"
#define SENSOR_DIM 8
// k = floor(t / T + SAMPLE_TOL): a time within SAMPLE_TOL sample periods before a sample instant
// kT counts as that instant, so accumulated rounding in d->time (t = 2.019999999999999 after 1010
// steps of 0.002 s, where kT = 2.02) does not shift the sample index. Mirrored in admittance_bench/env/compliant.py.
#define SAMPLE_TOL 1e-6
#define PAPER_DEFAULT_SCALE 1000.0
#define PAPER_DEFAULT_PERIOD 0.01

enum {
  PROFILE_CONSTANT = 0, PROFILE_SINUSOID, PROFILE_PIECEWISE, PROFILE_PAPER, PROFILE_STEP,
  PROFILE_RANDOM_WALK, NPROFILE
};
static const char* kProfileNames[NPROFILE] = {"constant", "sinusoid", "piecewise", "paper", "step",
                                              "random_walk"};
#define WALK_DEFAULT_HORIZON 60.0
#define MAX_SEED 9007199254740992.0  // 2^53: every integer up to it is exact in a double

// config attributes, and which profiles use each one (bit mask over profiles; all = every profile)
enum {
  A_SITE = 0, A_SURFACE, A_PROFILE, A_CLAMP,
  A_STIFFNESS, A_DAMPING,
  A_K_AMP, A_K_FREQ, A_K_PHASE, A_C_AMP, A_C_FREQ, A_C_PHASE,
  A_TIMES, A_K_VALUES, A_C_VALUES,
  A_SCALE, A_PERIOD, A_RATE,
  A_FRICTION_VISCOUS, A_FRICTION_COULOMB, A_SLIP_VELOCITY,
  A_STEP_K, A_STEP_C, A_STEP_START, A_STEP_END,
  A_WALK_STEP, A_WALK_BOUND, A_SEED, A_HORIZON,
  NATTR
};
static const char* kAttributes[NATTR] = {
  "site", "surface", "profile", "clamp",
  "stiffness", "damping",
  "stiffness_amplitude", "stiffness_frequency", "stiffness_phase",
  "damping_amplitude", "damping_frequency", "damping_phase",
  "times", "stiffness_values", "damping_values",
  "scale", "period", "rate",
  "friction_viscous", "friction_coulomb", "slip_velocity",
  "step_stiffness", "step_damping", "step_start", "step_end",
  "walk_step", "walk_bound", "seed", "horizon",
};
#define P(x) (1 << (x))
#define ALL ((1 << NPROFILE) - 1)
#define SIN P(PROFILE_SINUSOID)
#define STEP P(PROFILE_STEP)
#define WALK P(PROFILE_RANDOM_WALK)
#define KC (P(PROFILE_CONSTANT) | SIN | STEP | WALK)  // profiles with a base stiffness, damping
static const int kUsedBy[NATTR] = {
  ALL, ALL, ALL, ALL,
  KC, KC,
  SIN, SIN, SIN, SIN, SIN, SIN,
  P(PROFILE_PIECEWISE), P(PROFILE_PIECEWISE), P(PROFILE_PIECEWISE),
  P(PROFILE_PAPER), P(PROFILE_PAPER) | STEP | WALK, P(PROFILE_PAPER),
  ALL, ALL, ALL,
  STEP, STEP, STEP, STEP,
  WALK, WALK, WALK, WALK,
};

typedef struct {
  int site, surface;            // site ids
  int site_body, surface_body;  // body ids
  int profile, clamp;
  double k0, ka, kf, kp;        // sinusoid / constant: K(t) = k0 + ka sin(2 pi kf t + kp)
  double c0, ca, cf, cp;        // same for C(t)
  int npiece;                   // piecewise: zero-order hold of values over times
  double *times, *kvals, *cvals;
  double scale, period, rate;   // paper: eq. (76) sampled at period, scaled by scale
  double fv, mu, slip;          // tangential friction: viscous [N s/m], Coulomb mu, v_slip [m/s]
  double k1, c1, t_on, t_off;   // step: K, C = k1, c1 for samples with t_on <= kT < t_off
  int nwalk;                    // random_walk: K, C of samples 0 .. nwalk-1 (held after)
  double *kwalk, *cwalk;
} Config;

typedef struct {
  char msg[512];
} Err;

static int fail(Err* e, const char* fmt, const char* a, const char* b) {
  snprintf(e->msg, sizeof(e->msg), fmt, a, b);
  return -1;
}

static const char* attr(const mjModel* m, int instance, int a) {
  const char* v = mj_getPluginConfig(m, instance, kAttributes[a]);
  return (v && v[0]) ? v : NULL;
}

// parse a finite number occupying the whole string (surrounding spaces allowed)
static int parse_number(const char* s, double* out) {
  char* end;
  *out = strtod(s, &end);
  if (end == s || !isfinite(*out)) return 0;
  while (*end == ' ' || *end == '\t' || *end == '\n') end++;
  return *end == '\0';
}

static int get_number(const mjModel* m, int instance, int a, double dflt, int required,
                      double lo, const char* allowed, double* out, Err* e) {
  const char* v = attr(m, instance, a);
  if (!v) {
    if (required) return fail(e, "config '%s' is missing; allowed: %s", kAttributes[a], allowed);
    *out = dflt;
    return 0;
  }
  if (!parse_number(v, out)) {
    return fail(e, "config '%s' = '%s' is not a number; allowed: a finite number", kAttributes[a], v);
  }
  if (*out < lo) {
    char buf[256];
    snprintf(buf, sizeof(buf), "config '%s' = '%s' is out of range; allowed: %s",
             kAttributes[a], v, allowed);
    snprintf(e->msg, sizeof(e->msg), "%s", buf);
    return -1;
  }
  return 0;
}

// parse a whitespace-separated list of numbers into a malloc'd array
static int get_list(const mjModel* m, int instance, int a, double** out, int* n, Err* e) {
  const char* v = attr(m, instance, a);
  if (!v) {
    return fail(e, "config '%s' is missing; allowed: a space-separated list of numbers%s",
                kAttributes[a], "");
  }
  int cap = 8, cnt = 0;
  double* arr = (double*)malloc(cap * sizeof(double));
  const char* s = v;
  while (1) {
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == ',') s++;
    if (!*s) break;
    char* end;
    double x = strtod(s, &end);
    if (end == s || !isfinite(x) || (*end && *end != ' ' && *end != '\t' && *end != '\n' && *end != ',')) {
      free(arr);
      return fail(e, "config '%s' = '%s' is not a list of numbers; allowed: a space-separated "
                  "list of finite numbers", kAttributes[a], v);
    }
    if (cnt == cap) {
      cap *= 2;
      arr = (double*)realloc(arr, cap * sizeof(double));
    }
    arr[cnt++] = x;
    s = end;
  }
  if (cnt == 0) {
    free(arr);
    return fail(e, "config '%s' is empty; allowed: a space-separated list of numbers%s",
                kAttributes[a], "");
  }
  *out = arr;
  *n = cnt;
  return 0;
}

static void config_free(Config* c) {
  if (!c) return;
  free(c->times);
  free(c->kvals);
  free(c->cvals);
  free(c->kwalk);
  free(c->cwalk);
  free(c);
}

static int get_site(const mjModel* m, int instance, int a, int* out, Err* e) {
  const char* v = attr(m, instance, a);
  if (!v) return fail(e, "config '%s' is missing; allowed: %s", kAttributes[a], "the name of a site");
  *out = mj_name2id(m, mjOBJ_SITE, v);
  if (*out < 0) {
    return fail(e, "config '%s' = '%s' names no site in the model; allowed: the name of a site",
                kAttributes[a], v);
  }
  return 0;
}

// sinusoid (or constant) parameters of one coefficient: offset >= |amplitude| keeps it >= 0
static int get_sinusoid(const mjModel* m, int instance, int a_off, int a_amp, int a_freq,
                        int a_phase, int sinusoid, double* off, double* amp, double* freq,
                        double* phase, Err* e) {
  if (get_number(m, instance, a_off, 0, 1, 0, "a number >= 0", off, e)) return -1;
  *amp = *freq = *phase = 0;
  if (!sinusoid) return 0;
  if (get_number(m, instance, a_amp, 0, 0, -INFINITY, "a number", amp, e)) return -1;
  if (fabs(*amp) > *off) {
    char amp_s[64];
    snprintf(amp_s, sizeof(amp_s), "%.17g", *amp);
    return fail(e, "config '%s' = '%s' makes the coefficient negative; allowed: |amplitude| <= "
                "the offset", kAttributes[a_amp], amp_s);
  }
  if (get_number(m, instance, a_freq, 0, 0, 0, "a number >= 0 [Hz]", freq, e)) return -1;
  if (get_number(m, instance, a_phase, 0, 0, -INFINITY, "a number [rad]", phase, e)) return -1;
  return 0;
}

// splitmix64 (Steele, Lea, Flood 2014): the walk's increments, reproducible from the seed alone
static uint64_t splitmix64(uint64_t* state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// a uniform draw in [-1, 1) from the top 53 bits
static double symmetric_uniform(uint64_t* state) {
  return 2.0 * ((double)(splitmix64(state) >> 11) * 0x1.0p-53) - 1.0;
}

// one step of a walk reflected at +-bound (|increment| <= bound keeps one reflection enough)
static double reflect(double w, double bound) {
  if (w > bound) return 2.0 * bound - w;
  if (w < -bound) return -2.0 * bound - w;
  return w;
}

// log K and log C walk from 0 by uniform increments in [-step, step], reflected at +-bound, one
// increment of each per sample (K's first); K = k0 exp(w_K), C = c0 exp(w_C)
static int build_walk(Config* c, double step, double bound, double seed, double horizon) {
  c->nwalk = (int)floor(horizon / c->period + SAMPLE_TOL) + 1;
  c->kwalk = (double*)malloc(c->nwalk * sizeof(double));
  c->cwalk = (double*)malloc(c->nwalk * sizeof(double));
  if (!c->kwalk || !c->cwalk) return -1;
  uint64_t state = (uint64_t)seed;
  double wk = 0, wc = 0;
  for (int i = 0; i < c->nwalk; i++) {
    if (i > 0) {
      wk = reflect(wk + step * symmetric_uniform(&state), bound);
      wc = reflect(wc + step * symmetric_uniform(&state), bound);
    }
    c->kwalk[i] = c->k0 * exp(wk);
    c->cwalk[i] = c->c0 * exp(wc);
  }
  return 0;
}

static int get_period(const mjModel* m, int instance, Config* c, Err* e) {
  if (get_number(m, instance, A_PERIOD, PAPER_DEFAULT_PERIOD, 0, 0, "a number > 0 [s]",
                 &c->period, e)) return -1;
  if (c->period == 0) {
    return fail(e, "config 'period' = '%s' is out of range; allowed: %s",
                attr(m, instance, A_PERIOD), "a number > 0 [s]");
  }
  return 0;
}

static int parse_config(const mjModel* m, int instance, Config* c, Err* e) {
  if (get_site(m, instance, A_SITE, &c->site, e)) return -1;
  if (get_site(m, instance, A_SURFACE, &c->surface, e)) return -1;
  if (c->site == c->surface) {
    return fail(e, "config 'surface' = '%s' is the robot site; allowed: %s",
                attr(m, instance, A_SURFACE), "a site on the environment body");
  }
  c->site_body = m->site_bodyid[c->site];
  c->surface_body = m->site_bodyid[c->surface];

  const char* allowed_profiles = "constant, sinusoid, piecewise, paper, step, random_walk";
  const char* prof = attr(m, instance, A_PROFILE);
  if (!prof) return fail(e, "config '%s' is missing; allowed: %s", "profile", allowed_profiles);
  c->profile = -1;
  for (int i = 0; i < NPROFILE; i++) {
    if (!strcmp(prof, kProfileNames[i])) c->profile = i;
  }
  if (c->profile < 0) {
    return fail(e, "config 'profile' = '%s' is unknown; allowed: %s", prof, allowed_profiles);
  }
  for (int a = 0; a < NATTR; a++) {
    if (attr(m, instance, a) && !(kUsedBy[a] & P(c->profile))) {
      return fail(e, "config '%s' is not used by profile '%s'; remove it or change the profile",
                  kAttributes[a], prof);
    }
  }

  const char* clamp = attr(m, instance, A_CLAMP);
  if (!clamp || !strcmp(clamp, "true")) {
    c->clamp = 1;
  } else if (!strcmp(clamp, "false")) {
    c->clamp = 0;
  } else {
    return fail(e, "config 'clamp' = '%s' is not a boolean; allowed: %s", clamp, "true, false");
  }

  if (get_number(m, instance, A_FRICTION_VISCOUS, 0, 0, 0, "a number >= 0 [N s/m]", &c->fv, e))
    return -1;
  if (get_number(m, instance, A_FRICTION_COULOMB, 0, 0, 0, "a number >= 0", &c->mu, e)) return -1;
  if (get_number(m, instance, A_SLIP_VELOCITY, 1e-3, 0, 0, "a number > 0 [m/s]", &c->slip, e))
    return -1;
  if (c->slip == 0) {
    return fail(e, "config 'slip_velocity' = '%s' is out of range; allowed: %s",
                attr(m, instance, A_SLIP_VELOCITY), "a number > 0 [m/s]");
  }

  switch (c->profile) {
  case PROFILE_CONSTANT:
  case PROFILE_SINUSOID: {
    int sinusoid = c->profile == PROFILE_SINUSOID;
    if (get_sinusoid(m, instance, A_STIFFNESS, A_K_AMP, A_K_FREQ, A_K_PHASE, sinusoid,
                     &c->k0, &c->ka, &c->kf, &c->kp, e)) return -1;
    if (get_sinusoid(m, instance, A_DAMPING, A_C_AMP, A_C_FREQ, A_C_PHASE, sinusoid,
                     &c->c0, &c->ca, &c->cf, &c->cp, e)) return -1;
    break;
  }
  case PROFILE_PIECEWISE: {
    int nt, nk, nc;
    if (get_list(m, instance, A_TIMES, &c->times, &nt, e)) return -1;
    if (get_list(m, instance, A_K_VALUES, &c->kvals, &nk, e)) return -1;
    if (get_list(m, instance, A_C_VALUES, &c->cvals, &nc, e)) return -1;
    char counts[96];
    snprintf(counts, sizeof(counts), "%d times, %d stiffness_values, %d damping_values", nt, nk, nc);
    if (nk != nt || nc != nt) {
      return fail(e, "config 'times', 'stiffness_values', 'damping_values' have %s; allowed: %s",
                  counts, "lists of equal length");
    }
    c->npiece = nt;
    for (int i = 1; i < nt; i++) {
      if (!(c->times[i] > c->times[i - 1])) {
        return fail(e, "config 'times' = '%s' is not strictly increasing; allowed: %s",
                    attr(m, instance, A_TIMES), "strictly increasing times [s]");
      }
    }
    for (int i = 0; i < nt; i++) {
      if (c->kvals[i] < 0) {
        return fail(e, "config 'stiffness_values' = '%s' has a negative value; allowed: %s",
                    attr(m, instance, A_K_VALUES), "values >= 0 [N/m]");
      }
      if (c->cvals[i] < 0) {
        return fail(e, "config 'damping_values' = '%s' has a negative value; allowed: %s",
                    attr(m, instance, A_C_VALUES), "values >= 0 [N s/m]");
      }
    }
    break;
  }
  case PROFILE_PAPER:
    if (get_number(m, instance, A_SCALE, PAPER_DEFAULT_SCALE, 0, 0, "a number >= 0 [N/m]",
                   &c->scale, e)) return -1;
    if (get_period(m, instance, c, e)) return -1;
    if (get_number(m, instance, A_RATE, 1.0, 0, 0, "a number >= 0", &c->rate, e)) return -1;
    break;
  case PROFILE_STEP:
    if (get_number(m, instance, A_STIFFNESS, 0, 1, 0, "a number >= 0", &c->k0, e)) return -1;
    if (get_number(m, instance, A_DAMPING, 0, 1, 0, "a number >= 0", &c->c0, e)) return -1;
    if (get_number(m, instance, A_STEP_K, 0, 1, 0, "a number >= 0", &c->k1, e)) return -1;
    if (get_number(m, instance, A_STEP_C, 0, 1, 0, "a number >= 0", &c->c1, e)) return -1;
    if (get_number(m, instance, A_STEP_START, 0, 1, -INFINITY, "a time [s]", &c->t_on, e))
      return -1;
    if (get_number(m, instance, A_STEP_END, 0, 1, -INFINITY, "a time [s]", &c->t_off, e))
      return -1;
    if (!(c->t_off > c->t_on)) {
      return fail(e, "config 'step_end' = '%s' is out of range; allowed: %s",
                  attr(m, instance, A_STEP_END), "a time after step_start [s]");
    }
    if (get_period(m, instance, c, e)) return -1;
    break;
  case PROFILE_RANDOM_WALK: {
    double step, bound, seed, horizon;
    if (get_number(m, instance, A_STIFFNESS, 0, 1, 0, "a number >= 0", &c->k0, e)) return -1;
    if (get_number(m, instance, A_DAMPING, 0, 1, 0, "a number >= 0", &c->c0, e)) return -1;
    if (get_number(m, instance, A_WALK_BOUND, 0, 1, 0, "a number >= 0", &bound, e)) return -1;
    if (get_number(m, instance, A_WALK_STEP, 0, 1, 0, "a number >= 0", &step, e)) return -1;
    if (step > bound) {
      return fail(e, "config 'walk_step' = '%s' is out of range; allowed: %s",
                  attr(m, instance, A_WALK_STEP), "a number in [0, walk_bound]");
    }
    if (get_number(m, instance, A_SEED, 0, 0, 0, "an integer in [0, 2**53]", &seed, e)) return -1;
    if (seed != floor(seed) || seed > MAX_SEED) {
      return fail(e, "config 'seed' = '%s' is out of range; allowed: %s",
                  attr(m, instance, A_SEED), "an integer in [0, 2**53]");
    }
    if (get_period(m, instance, c, e)) return -1;
    if (get_number(m, instance, A_HORIZON, WALK_DEFAULT_HORIZON, 0, 0, "a number > 0 [s]",
                   &horizon, e)) return -1;
    if (horizon == 0 || horizon / c->period > 1e6) {
      return fail(e, "config 'horizon' = '%s' is out of range; allowed: %s",
                  attr(m, instance, A_HORIZON), "a number > 0 [s], at most 1e6 periods");
    }
    if (build_walk(c, step, bound, seed, horizon)) {
      return fail(e, "config 'horizon' = '%s' is out of range; allowed: %s",
                  attr(m, instance, A_HORIZON), "a walk that fits in memory");
    }
    break;
  }
  }
  return 0;
}

// K(t) [N/m] and C(t) [N s/m]
static void coefficients(const Config* c, double t, double* K, double* C) {
  switch (c->profile) {
  case PROFILE_CONSTANT:
    *K = c->k0;
    *C = c->c0;
    return;
  case PROFILE_SINUSOID:
    *K = c->k0 + c->ka * sin(2.0 * mjPI * c->kf * t + c->kp);
    *C = c->c0 + c->ca * sin(2.0 * mjPI * c->cf * t + c->cp);
    return;
  case PROFILE_PIECEWISE: {
    int i = 0;  // last index with times[i] <= t; before times[0], hold the first value
    while (i + 1 < c->npiece && c->times[i + 1] <= t) i++;
    *K = c->kvals[i];
    *C = c->cvals[i];
    return;
  }
  case PROFILE_PAPER: {
    // eq. (76): c(k) = 0.15 (sin(0.05 k) + 1.1); K = s (1 + c), C = s c
    double k = floor(t / c->period + SAMPLE_TOL);
    double ck = 0.15 * (sin(0.05 * c->rate * k) + 1.1);
    *K = c->scale * (1.0 + ck);
    *C = c->scale * ck;
    return;
  }
  case PROFILE_STEP: {
    double tk = floor(t / c->period + SAMPLE_TOL) * c->period;  // the sample instant
    int hard = tk >= c->t_on && tk < c->t_off;
    *K = hard ? c->k1 : c->k0;
    *C = hard ? c->c1 : c->c0;
    return;
  }
  case PROFILE_RANDOM_WALK: {
    double k = floor(t / c->period + SAMPLE_TOL);
    int i = k < 0 ? 0 : (k >= c->nwalk ? c->nwalk - 1 : (int)k);
    *K = c->kwalk[i];
    *C = c->cwalk[i];
    return;
  }
  }
}

// out = [f, delta, K, C, ddelta, F_t (3)]
static void evaluate(const mjModel* m, const mjData* d, const Config* c, double out[SENSOR_DIM]) {
  const mjtNum* ps = d->site_xpos + 3 * c->surface;
  const mjtNum* ph = d->site_xpos + 3 * c->site;
  const mjtNum* R = d->site_xmat + 9 * c->surface;
  double n[3] = {R[2], R[5], R[8]};
  double vs[6], vh[6];
  mj_objectVelocity(m, d, mjOBJ_SITE, c->surface, vs, 0);
  mj_objectVelocity(m, d, mjOBJ_SITE, c->site, vh, 0);
  double delta = n[0] * (ps[0] - ph[0]) + n[1] * (ps[1] - ph[1]) + n[2] * (ps[2] - ph[2]);
  double ddelta = n[0] * (vs[3] - vh[3]) + n[1] * (vs[4] - vh[4]) + n[2] * (vs[5] - vh[5]);
  double K = 0, C = 0;
  coefficients(c, d->time, &K, &C);
  double f = 0;
  if (delta > 0) {
    f = -(K * delta + C * ddelta);
    if (c->clamp && f > 0) f = 0;
  }
  out[0] = f;
  out[1] = delta;
  out[2] = K;
  out[3] = C;
  out[4] = ddelta;
  out[5] = out[6] = out[7] = 0;
  if (delta > 0 && (c->fv != 0 || c->mu != 0)) {
    // slip velocity of the hand relative to the surface, projected on the surface plane;
    // n . (v_site - v_surface) = -ddelta
    double vt[3], speed2 = 0;
    for (int i = 0; i < 3; i++) {
      vt[i] = (vh[3 + i] - vs[3 + i]) + ddelta * n[i];
      speed2 += vt[i] * vt[i];
    }
    double speed = sqrt(speed2);
    double coulomb = c->mu * fabs(f) / (speed > c->slip ? speed : c->slip);
    for (int i = 0; i < 3; i++) out[5 + i] = -(c->fv + coulomb) * vt[i];
  }
}

//---------------------------------- callbacks -----------------------------------------------------

static int cb_nstate(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return 0;
}

static int cb_nsensordata(const mjModel* m, int instance, int sensor_id) {
  (void)m;
  (void)instance;
  (void)sensor_id;
  return SENSOR_DIM;
}

static int cb_init(const mjModel* m, mjData* d, int instance) {
  Config* c = (Config*)calloc(1, sizeof(Config));
  Err e = {{0}};
  if (!c || parse_config(m, instance, c, &e)) {
    config_free(c);
    mju_warning(PLUGIN_NAME ": %s", e.msg);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t)c;
  return 0;
}

static void cb_destroy(mjData* d, int instance) {
  config_free((Config*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void cb_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)m;
  (void)plugin_state;
  (void)plugin_data;
  (void)instance;
}

static void cb_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  const Config* c = (const Config*)d->plugin_data[instance];
  if (!c) return;
  double out[SENSOR_DIM];
  evaluate(m, d, c, out);
  if (capability_bit & mjPLUGIN_PASSIVE) {
    int sliding = out[5] != 0 || out[6] != 0 || out[7] != 0;
    if (out[0] != 0 || sliding) {
      const mjtNum* R = d->site_xmat + 9 * c->surface;
      // force on the hand: f along u = -n, plus the tangential friction (added only when
      // nonzero, so that without friction the force is the frictionless law's to the bit)
      mjtNum F[3] = {-out[0] * R[2], -out[0] * R[5], -out[0] * R[8]};
      if (sliding) {
        for (int i = 0; i < 3; i++) F[i] += out[5 + i];
      }
      mjtNum Fr[3] = {-F[0], -F[1], -F[2]};
      mjtNum torque[3] = {0, 0, 0};
      mjtNum point[3] = {d->site_xpos[3 * c->site], d->site_xpos[3 * c->site + 1],
                         d->site_xpos[3 * c->site + 2]};
      mj_applyFT(m, d, F, torque, point, c->site_body, d->qfrc_passive);
      if (m->body_weldid[c->surface_body] != 0) {
        mj_applyFT(m, d, Fr, torque, point, c->surface_body, d->qfrc_passive);
      }
    }
  }
  if (capability_bit & mjPLUGIN_SENSOR) {
    for (int i = 0; i < m->nsensor; i++) {
      if (m->sensor_type[i] == mjSENS_PLUGIN && m->sensor_plugin[i] == instance) {
        memcpy(d->sensordata + m->sensor_adr[i], out, SENSOR_DIM * sizeof(mjtNum));
      }
    }
  }
}

mjPLUGIN_LIB_INIT(admittance_bench_compliant_env) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = PLUGIN_NAME;
  plugin.capabilityflags = mjPLUGIN_PASSIVE | mjPLUGIN_SENSOR;
  plugin.needstage = mjSTAGE_VEL;
  plugin.nattribute = NATTR;
  plugin.attributes = kAttributes;
  plugin.nstate = cb_nstate;
  plugin.nsensordata = cb_nsensordata;
  plugin.init = cb_init;
  plugin.destroy = cb_destroy;
  // no copy callback: mj_copyData keeps dest's own plugin_data (built by its init from the same
  // attributes), so there is nothing to copy
  plugin.reset = cb_reset;
  plugin.compute = cb_compute;
  mjp_registerPlugin(&plugin);
}
