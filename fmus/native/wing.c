/* The native Wing: models/wing.py FlappingWing.forces and advance_unsteady stepped in C on the constants the
   export computed from the planform (area, aspect ratio, mean chord, Glauert's span efficiency, Wagner's
   rates, the added mass) and on the section table of models/lift_curves.py (the NACA 0012 curve at the wing's
   Reynolds number); the incident wave at the wing from models/waves.py WaveProbe's coefficients.  Lift models:
   linear, NACA 0012 static, NACA 0012 with Leishman-Beddoes dynamic stall (models/dynamic_stall.py's recursion
   on the separation table the export inverted from the section data), each with or without Wagner lift and
   added mass. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "flapfoil_fmu.h"

#define WAGNER 4

static const char *const OUTPUTS[] = {"heave_force", "pitch_moment", "thrust", "lift", "drag", "angle_of_attack",
                                      "effective_angle_of_attack", "inflow_angle", "pivot_torque", "actuator_power",
                                      "wing_vertical_velocity", "wing_vertical_displacement",
                                      "incident_vertical_velocity", "incident_wave_elevation", "theta_rate",
                                      "stalled"};
#define N_OUT 16
static const char *const INPUTS[] = {"heave", "pitch", "heave_velocity", "pitch_velocity", "heave_acceleration",
                                     "pitch_acceleration", "theta", "ship_speed"};
enum { HEAVE, PITCH, HEAVE_VELOCITY, PITCH_VELOCITY, HEAVE_ACCELERATION, PITCH_ACCELERATION, THETA, SHIP_SPEED,
       N_IN };

typedef struct {
    double wagner[WAGNER], theta_prev, theta_rate_prev, time, grid_step;
    double alpha_f, f2, cn_vortex, tau_v, cv_prev; /* LeishmanBeddoes.state */
} Dynamic;

/* models/dynamic_stall.py LeishmanBeddoes: its constants and the static section's C_N, C_C and f tables */
typedef struct {
    double T_P, T_f, T_v, T_vl, K0, K1, K2, normal_slope, critical_normal_force, stall_angle;
    int pitch_up_only, n;
    const double *alpha, *cn, *cc, *f;
    double ds, e_p, e_f, e_v, e_v_half, e_v_shed;
} DynamicStall;

typedef struct {
    /* FlappingWing's constants; speed and what follows it (set_speed): three_quarter_lever, wagner_rates, the
       decays; nominal_speed the exported speed parameter */
    double speed, nominal_speed, arm, z_r, z_mean, rho, area, mean_chord, semichord, a, three_quarter_lever,
        added_mass;
    double wagner_b[WAGNER], wagner_rates[WAGNER], wagner_gain[WAGNER], wagner_direct, pivot_fraction;
    int relative_inflow, lift_normal_to_chord, inflow_pressure, unsteady, include_thrust_moment;
    /* LiftCurve's */
    int model, parametric;
    double chi, span_factor, profile_drag, induced_drag_factor, aspect_ratio, stall_angle;
    const double *alpha, *cl, *cd;
    int n_table;
    double decay_dt, decay[WAGNER];
    DynamicStall lb;
    WaveSums sums; /* columns: vertical velocity, elevation */
    int input[N_IN], output[N_OUT];
    Dynamic dynamic;
} Wing;

static void restored(Instance *self)
{
    Wing *w = (Wing *)ff_unit_data(self);
    w->sums.h = 0.0;
    if (w->dynamic.grid_step > 0) ff_wave_sums_grid_step(&w->sums, w->dynamic.grid_step);
}

/* Python's float x % y (the sign of y) */
static double python_mod(double x, double y)
{
    double r = fmod(x, y);
    if (r != 0.0) {
        if ((y < 0) != (r < 0)) r += y;
    } else {
        r = copysign(0.0, y);
    }
    return r;
}

/* LiftCurve._section_scalar */
static void section(const Wing *w, double alpha_eff, double *cl, double *cd)
{
    double a = python_mod(alpha_eff + FF_PI, 2 * FF_PI) - FF_PI, mag = fabs(a), c_l, c_d;
    const double *xs = w->alpha;
    int n = w->n_table, lo = 0, hi = n; /* bisect_right */
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (mag < xs[mid]) hi = mid; else lo = mid + 1;
    }
    int j = lo - 1;
    j = j < 0 ? 0 : j > n - 2 ? n - 2 : j;
    if (mag >= xs[n - 1]) {
        c_l = w->cl[n - 1];
        c_d = w->cd[n - 1];
    } else {
        double dx = mag - xs[j], h = xs[j + 1] - xs[j];
        c_l = (w->cl[j + 1] - w->cl[j]) / h * dx + w->cl[j];
        c_d = (w->cd[j + 1] - w->cd[j]) / h * dx + w->cd[j];
    }
    *cl = a > 0 ? c_l : a < 0 ? -c_l : 0.0;
    *cd = c_d;
}

/* LiftCurve.coefficients for a float */
static void coefficients(const Wing *w, double alpha, double *cl, double *cd)
{
    if (w->model == 0) {
        *cl = w->chi * 2 * FF_PI * w->span_factor * alpha;
        *cd = w->parametric ? w->profile_drag + w->induced_drag_factor * *cl * *cl : 0.0;
        return;
    }
    double cls, cds;
    section(w, alpha * w->span_factor, &cls, &cds);
    *cl = w->chi * cls;
    *cd = cds + *cl * *cl / (FF_PI * w->aspect_ratio);
}

typedef struct {
    double heave, pitch, heave_velocity, pitch_velocity, theta, theta_rate, v_inc, heave_acceleration,
        pitch_acceleration, theta_acceleration;
} Kinematics;

static double three_quarter_chord_angle(const Wing *w, const Kinematics *k)
{
    double vrel = (w->relative_inflow ? k->v_inc : 0.0) - (k->heave_velocity - w->arm * k->pitch_velocity);
    double alpha = k->theta - k->pitch + atan2(vrel, w->speed);
    return alpha + w->three_quarter_lever * (k->theta_rate - k->pitch_velocity);
}

static double wagner_sum(const Wing *w)
{
    double s = 0.0;
    for (int i = 0; i < WAGNER; ++i) s += w->dynamic.wagner[i];
    return s;
}

static int bisect_right(const double *xs, int n, double x)
{
    int lo = 0, hi = n;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (x < xs[mid]) hi = mid; else lo = mid + 1;
    }
    return lo;
}

static int clamp_index(int j, int n) { return j < 0 ? 0 : j > n - 2 ? n - 2 : j; }

/* dynamic_stall._interp */
static double interp(const double *xs, const double *ys, int n, double x)
{
    if (x >= xs[n - 1]) return ys[n - 1];
    int j = clamp_index(bisect_right(xs, n, x) - 1, n);
    return ys[j] + (ys[j + 1] - ys[j]) * (x - xs[j]) / (xs[j + 1] - xs[j]);
}

static double kirchhoff(double f)
{
    double r = 0.5 * (1.0 + sqrt(f));
    return r * r;
}

/* LeishmanBeddoes.advance */
static void lb_advance(DynamicStall *lb, Dynamic *d, double alpha_e, double ds)
{
    if (ds != lb->ds) {
        lb->ds = ds;
        lb->e_p = exp(-ds / lb->T_P);
        lb->e_f = exp(-ds / lb->T_f);
        lb->e_v = exp(-ds / lb->T_v);
        lb->e_v_half = exp(-0.5 * ds / lb->T_v);
        lb->e_v_shed = exp(-2.0 * ds / lb->T_v);
    }
    d->alpha_f = lb->e_p * d->alpha_f + (1.0 - lb->e_p) * alpha_e;
    double f_lagged = interp(lb->alpha, lb->f, lb->n, fabs(d->alpha_f));
    d->f2 = lb->e_f * d->f2 + (1.0 - lb->e_f) * f_lagged;
    int separated = lb->normal_slope * fabs(d->alpha_f) > lb->critical_normal_force;
    double tau = d->tau_v;
    if (tau > 0.0) {
        tau += ds;
        if (tau > lb->T_vl && !separated) tau = 0.0;
        else if (tau > 2.0 * lb->T_vl && separated) tau = ds;
    } else if (separated) {
        tau = ds;
    }
    d->tau_v = tau;
    double cv = lb->normal_slope * alpha_e * (1.0 - kirchhoff(d->f2));
    if (0.0 < tau && tau <= lb->T_vl && (!lb->pitch_up_only || alpha_e * (alpha_e - d->alpha_f) > 0.0))
        d->cn_vortex = lb->e_v * d->cn_vortex + (cv - d->cv_prev) * lb->e_v_half;
    else
        d->cn_vortex = lb->e_v_shed * d->cn_vortex;
    d->cv_prev = cv;
}

/* LeishmanBeddoes.coefficients: section C_l, C_d, C_m about c/4, stalled */
static void lb_coefficients(const DynamicStall *lb, const Dynamic *d, double alpha_e, double *cl, double *cd,
                            double *cm, int *stalled)
{
    double mag = fabs(alpha_e), cn_st, cc_st, f_st;
    const double *xs = lb->alpha;
    int n = lb->n;
    if (mag >= xs[n - 1]) {
        cn_st = lb->cn[n - 1];
        cc_st = lb->cc[n - 1];
        f_st = lb->f[n - 1];
    } else {
        int j = clamp_index(bisect_right(xs, n, mag) - 1, n);
        double w = (mag - xs[j]) / (xs[j + 1] - xs[j]);
        cn_st = lb->cn[j] + (lb->cn[j + 1] - lb->cn[j]) * w;
        cc_st = lb->cc[j] + (lb->cc[j + 1] - lb->cc[j]) * w;
        f_st = lb->f[j] + (lb->f[j + 1] - lb->f[j]) * w;
    }
    if (!(alpha_e >= 0)) cn_st = -cn_st;
    double f2 = d->f2, slope_a = lb->normal_slope * alpha_e, r2 = sqrt(f2), r_st = sqrt(f_st);
    double cn_f = cn_st + slope_a * 0.25 * (r2 - r_st) * (2.0 + r2 + r_st);
    double cc = cc_st + 0.95 * slope_a * alpha_e * (r2 - r_st); /* RECOVERY_FACTOR */
    double cn = cn_f + d->cn_vortex, s = sin(alpha_e), c = cos(alpha_e);
    *cl = cn * c + cc * s;
    *cd = cn * s - cc * c;
    double tau = d->tau_v;
    double x_vortex = (0.0 < tau && tau <= lb->T_vl) ? 0.2 * (1.0 - cos(FF_PI * tau / lb->T_vl)) : 0.4;
    *cm = (lb->K0 + lb->K1 * (1.0 - f2) + lb->K2 * sin(FF_PI * f2 * f2)) * cn_f - x_vortex * d->cn_vortex;
    *stalled = d->tau_v > 0.0 || fabs(d->alpha_f) > lb->stall_angle;
}

/* FlappingWing.set_speed (the caller has checked that U is finite and > 0) and _speed_constants */
static void set_speed(Wing *w, double U)
{
    if (U == w->speed) return;
    w->speed = U;
    for (int i = 0; i < WAGNER; ++i) w->wagner_rates[i] = w->wagner_b[i] * U / w->semichord;
    w->decay_dt = NAN;
    w->three_quarter_lever = (0.5 - w->a) * w->semichord / U;
}

/* Wing._evaluate (fmus/wing_slave.py): the ship_speed input when > 0, the speed parameter when 0 */
static int speed_input(Instance *self, const Wing *w, double *U, char *err, size_t size)
{
    double value = ff_real(self, w->input[SHIP_SPEED]);
    if (value < 0) {
        char text[40];
        snprintf(err, size, "ship_speed = %s m/s: expected a speed through the water > 0 m/s (0: not connected, "
                 "the parameter speed is used)", ff_repr(value, text, sizeof text));
        return -1;
    }
    *U = value > 0 ? value : w->nominal_speed;
    return 0;
}

/* FlappingWing.advance_unsteady */
static void advance(Wing *w, const Kinematics *k, double dt)
{
    double a34 = 0.0;
    if (w->unsteady) {
        if (dt != w->decay_dt) {
            w->decay_dt = dt;
            for (int i = 0; i < WAGNER; ++i) w->decay[i] = exp(-w->wagner_rates[i] * dt);
        }
        a34 = three_quarter_chord_angle(w, k);
        for (int i = 0; i < WAGNER; ++i)
            w->dynamic.wagner[i] = w->decay[i] * w->dynamic.wagner[i] + (1.0 - w->decay[i]) * w->wagner_gain[i] * a34;
    }
    if (w->model == 2) { /* its lags run on the circulatory angle the Wagner states give */
        double alpha_e;
        if (w->unsteady) {
            alpha_e = w->wagner_direct * a34 + wagner_sum(w);
        } else {
            double vrel = (w->relative_inflow ? k->v_inc : 0.0) - (k->heave_velocity - w->arm * k->pitch_velocity);
            alpha_e = k->theta - k->pitch + atan2(vrel, w->speed);
        }
        lb_advance(&w->lb, &w->dynamic, alpha_e * w->span_factor, w->speed * dt / w->semichord);
    }
}

/* FlappingWing.forces: the outputs in OUTPUTS' order (the first 12 and stalled) */
static void forces(const Wing *w, const Kinematics *k, double *out)
{
    double U = w->speed, arm = w->arm;
    double zdot = k->heave_velocity - arm * k->pitch_velocity;
    double vrel = (w->relative_inflow ? k->v_inc : 0.0) - zdot;
    double phi = atan2(vrel, U);
    double alpha = k->theta - k->pitch + phi;
    double alpha_lift = w->unsteady ? w->wagner_direct * (alpha + w->three_quarter_lever * (k->theta_rate
                                      - k->pitch_velocity)) + wagner_sum(w) : alpha;
    double q = 0.5 * w->rho * (w->inflow_pressure ? (U * U + vrel * vrel) : U * U) * w->area;
    double cl, cd, cm = 0.0;
    int stalled = 0;
    if (w->model != 2) {
        coefficients(w, alpha_lift, &cl, &cd);
    } else { /* section loads with the dynamic-stall states, C_m about the quarter chord; LiftCurve.finite_wing */
        double cls, cds;
        lb_coefficients(&w->lb, &w->dynamic, alpha_lift * w->span_factor, &cls, &cds, &cm, &stalled);
        cl = w->chi * cls;
        cd = cds + cl * cl / (FF_PI * w->aspect_ratio);
    }
    double lift = q * cl, drag = q * cd, noncirculatory_moment = 0.0;
    if (w->unsteady) {
        double b = w->semichord, a = w->a;
        double zdd = k->heave_acceleration - arm * k->pitch_acceleration;
        double ad = k->theta_rate - k->pitch_velocity;
        double add = k->theta_acceleration - k->pitch_acceleration;
        lift += w->added_mass * (-zdd + U * ad - b * a * add);
        noncirculatory_moment = w->added_mass * (-b * a * zdd - U * b * (0.5 - a) * ad - b * b * (0.125 + a * a) * add);
    }
    double s = sin(phi), c = cos(phi), thrust, fz;
    if (w->lift_normal_to_chord) {
        double psi = k->pitch - k->theta;
        thrust = lift * sin(psi) - drag * c;
        fz = lift * cos(psi) + drag * s;
    } else {
        thrust = lift * s - drag * c;
        fz = lift * c + drag * s;
    }
    double displacement = k->heave - arm * k->pitch;
    double m5 = -arm * fz + (w->include_thrust_moment ? (w->z_mean + displacement - w->z_r) * thrust : 0.0);
    double normal = (w->lift_normal_to_chord ? lift : lift * cos(alpha)) + drag * sin(alpha);
    double pivot_torque;
    if (w->model != 2) {
        double x_cp = fabs(alpha) <= w->stall_angle ? 0.25 : 0.25 + 0.25 * fmin(1.0, fabs(sin(alpha)));
        pivot_torque = normal * (w->pivot_fraction - x_cp) * w->mean_chord + noncirculatory_moment;
        stalled = fabs(alpha_lift) > w->stall_angle;
    } else {
        pivot_torque = ((normal * (w->pivot_fraction - 0.25) + q * w->chi * cm) * w->mean_chord + noncirculatory_moment);
    }
    out[0] = fz;
    out[1] = m5;
    out[2] = thrust;
    out[3] = lift;
    out[4] = drag;
    out[5] = alpha;
    out[6] = alpha_lift;
    out[7] = phi;
    out[8] = pivot_torque;
    out[9] = -pivot_torque * k->theta_rate;
    out[10] = zdot;
    out[11] = displacement;
    out[15] = stalled ? 1.0 : 0.0;
}

static double probe(Wing *w, int column, double t, double step)
{
    const double *row = ff_wave_sums_on_grid(&w->sums, t, step);
    if (row) {
        w->dynamic.grid_step = w->sums.h;
        return row[column];
    }
    double out[2];
    ff_wave_sums_at(&w->sums, t, out);
    return out[column];
}

/* Wing._evaluate (fmus/wing_slave.py) */
static int evaluate(Instance *self, Wing *w, double t, double dt, char *err, size_t size)
{
    Kinematics k;
    double U;
    if (speed_input(self, w, &U, err, size) != 0) return -1;
    set_speed(w, U);
    double v_inc = probe(w, 0, t, dt);
    double theta = ff_real(self, w->input[THETA]);
    double theta_rate = dt > 0 ? (theta - w->dynamic.theta_prev) / dt : 0.0;
    double theta_acc = dt > 0 ? (theta_rate - w->dynamic.theta_rate_prev) / dt : 0.0;
    k.heave = ff_real(self, w->input[HEAVE]);
    k.pitch = ff_real(self, w->input[PITCH]);
    k.heave_velocity = ff_real(self, w->input[HEAVE_VELOCITY]);
    k.pitch_velocity = ff_real(self, w->input[PITCH_VELOCITY]);
    k.theta = theta;
    k.theta_rate = theta_rate;
    k.v_inc = v_inc;
    k.heave_acceleration = ff_real(self, w->input[HEAVE_ACCELERATION]);
    k.pitch_acceleration = ff_real(self, w->input[PITCH_ACCELERATION]);
    k.theta_acceleration = theta_acc;
    Dynamic saved = w->dynamic;
    if (dt > 0) advance(w, &k, dt);
    double out[N_OUT];
    forces(w, &k, out);
    double sum = 0.0;
    for (int i = 0; i < 12; ++i) sum += out[i];
    if (!isfinite(sum + out[15])) {
        w->dynamic = saved;
        int used = snprintf(err, size, "the model's outputs are not finite (");
        for (int i = 0; i < 12 && used < (int)size; ++i)
            if (!isfinite(out[i]))
                used += snprintf(err + used, size - (size_t)used, "%s = %g, ", OUTPUTS[i], out[i]);
        if (used < (int)size) snprintf(err + used, size - (size_t)used, "...)");
        return -1;
    }
    out[12] = v_inc;
    out[13] = probe(w, 1, t, dt);
    out[14] = theta_rate;
    for (int i = 0; i < N_OUT; ++i) ff_set_real(self, w->output[i], out[i]);
    w->dynamic.theta_prev = theta;
    w->dynamic.theta_rate_prev = theta_rate;
    w->dynamic.time = t;
    return 0;
}

#define SCALAR(field, name) w->field = ff_scalar(self, name, err, size)
#define FLAG(field, name) w->field = (int)ff_scalar(self, name, err, size)

static int initialise(Instance *self, char *err, size_t size)
{
    Wing *w = (Wing *)calloc(1, sizeof(Wing));
    if (!w) { snprintf(err, size, "out of memory"); return -1; }
    ff_set_unit_data(self, w);
    err[0] = 0;
    SCALAR(nominal_speed, "speed");
    SCALAR(arm, "arm");
    SCALAR(z_r, "z_r");
    SCALAR(z_mean, "z_mean");
    SCALAR(rho, "rho");
    SCALAR(area, "area");
    SCALAR(mean_chord, "mean_chord");
    SCALAR(semichord, "semichord");
    SCALAR(a, "theodorsen_a");
    SCALAR(added_mass, "added_mass");
    SCALAR(wagner_direct, "wagner_direct");
    SCALAR(pivot_fraction, "pivot_fraction");
    FLAG(relative_inflow, "relative_inflow");
    FLAG(lift_normal_to_chord, "lift_normal_to_chord");
    FLAG(inflow_pressure, "inflow_pressure");
    FLAG(unsteady, "unsteady");
    FLAG(include_thrust_moment, "include_thrust_moment");
    FLAG(model, "lift_model");
    FLAG(parametric, "parametric_drag");
    SCALAR(chi, "chi");
    SCALAR(span_factor, "span_factor");
    SCALAR(profile_drag, "profile_drag");
    SCALAR(induced_drag_factor, "induced_drag_factor");
    SCALAR(aspect_ratio, "aspect_ratio");
    SCALAR(stall_angle, "stall_angle");
    if (err[0]) return -1;
    const Table *b = ff_table(self, "wagner_b", WAGNER, 1, err, size);
    const Table *g = ff_table(self, "wagner_gain", WAGNER, 1, err, size);
    if (!b || !g) return -1;
    memcpy(w->wagner_b, b->values, sizeof w->wagner_b);
    memcpy(w->wagner_gain, g->values, sizeof w->wagner_gain);
    w->speed = NAN; /* the first evaluate sets it and what follows it */
    if (w->model == 2) {
        DynamicStall *lb = &w->lb;
        static const char *const NAMES[10] = {"lb_T_P", "lb_T_f", "lb_T_v", "lb_T_vl", "lb_K0", "lb_K1", "lb_K2",
                                              "lb_normal_slope", "lb_critical_normal_force", "lb_stall_angle"};
        double *fields[10] = {&lb->T_P, &lb->T_f, &lb->T_v, &lb->T_vl, &lb->K0, &lb->K1, &lb->K2, &lb->normal_slope,
                              &lb->critical_normal_force, &lb->stall_angle};
        for (int i = 0; i < 10; ++i) *fields[i] = ff_scalar(self, NAMES[i], err, size);
        lb->pitch_up_only = (int)ff_scalar(self, "lb_vortex_pitch_up_only", err, size);
        if (err[0]) return -1;
        const Table *alpha = ff_table(self, "lb_alpha", -1, 1, err, size);
        if (!alpha) return -1;
        const Table *tables[3];
        static const char *const TABLES[3] = {"lb_cn", "lb_cc", "lb_f"};
        for (int i = 0; i < 3; ++i)
            if (!(tables[i] = ff_table(self, TABLES[i], alpha->rows, 1, err, size))) return -1;
        lb->n = alpha->rows;
        lb->alpha = alpha->values;
        lb->cn = tables[0]->values;
        lb->cc = tables[1]->values;
        lb->f = tables[2]->values;
        lb->ds = NAN;
        w->dynamic.f2 = 1.0; /* LeishmanBeddoes.reset */
    }
    if (w->model == 1) {
        const Table *alpha = ff_table(self, "section_alpha", -1, 1, err, size);
        if (!alpha) return -1;
        const Table *cl = ff_table(self, "section_cl", alpha->rows, 1, err, size);
        const Table *cd = ff_table(self, "section_cd", alpha->rows, 1, err, size);
        if (!cl || !cd) return -1;
        w->alpha = alpha->values;
        w->cl = cl->values;
        w->cd = cd->values;
        w->n_table = alpha->rows;
    }
    const Table *omega_e = ff_table(self, "omega_e", -1, 1, err, size);
    if (!omega_e) return -1;
    const Table *re = ff_table(self, "wave_re", omega_e->rows, 2, err, size);
    const Table *im = ff_table(self, "wave_im", omega_e->rows, 2, err, size);
    double ramp = ff_scalar(self, "ramp_duration", err, size);
    if (!re || !im || err[0]) return -1;
    if (ff_wave_sums_init(&w->sums, omega_e, re, im, ramp) != 0) { snprintf(err, size, "out of memory"); return -1; }
    for (int i = 0; i < N_IN; ++i) w->input[i] = ff_variable(self, INPUTS[i]);
    for (int i = 0; i < N_OUT; ++i) w->output[i] = ff_variable(self, OUTPUTS[i]);
    w->decay_dt = NAN;
    ff_set_dynamic_state(self, &w->dynamic, sizeof w->dynamic);
    ff_set_restore_hook(self, restored);
    w->dynamic.theta_prev = ff_real(self, w->input[THETA]);
    w->dynamic.theta_rate_prev = 0.0;
    return evaluate(self, w, 0.0, 0.0, err, size);
}

static int step(Instance *self, double t, double dt, char *err, size_t size)
{
    return evaluate(self, (Wing *)ff_unit_data(self), t + dt, dt, err, size);
}

static void release(Instance *self)
{
    Wing *w = (Wing *)ff_unit_data(self);
    if (!w) return;
    ff_wave_sums_free(&w->sums);
    free(w);
}

const UnitOps flapfoil_unit = {"Wing", initialise, step, release};
