/* flapfoil's native FMUs (FMI 2.0 co-simulation, C99, libc and libm only).

   The physics is defined once, in flapfoil's Python models: at export, fmus/native_build.py builds each unit's
   model objects from the scenario's parameter values with the pythonfmu FMU's own code and writes every matrix
   and table they step into resources/native.txt (format: docs/interoperability.md).  The C here only steps
   them: a matrix-vector product (the hull), the wave sums (every unit that sees the waves), the few scalar
   formulas of the pitch laws and of the wing's forces.

   flapfoil_fmu.c holds what every unit shares: the FMI functions, the variables (read from the resources,
   the same names, value references, causalities and start values as the pythonfmu FMU), the checks of the
   values set (non-finite refused, ranges, the parameters the tables were computed for) and FMU states.  A
   unit gives a UnitOps (hull.c, pitch_controller.c, wing.c). */
#ifndef FLAPFOIL_FMU_H
#define FLAPFOIL_FMU_H

#include <stddef.h>

#define FF_MESSAGE 4096
/* math.pi: C99 has no M_PI */
#define FF_PI 3.141592653589793

typedef struct Instance Instance;
typedef struct Resources Resources;

/* a table of the resources: name, shape (rows x cols), values row by row */
typedef struct {
    char name[64];
    int rows, cols;
    double *values;
} Table;

typedef struct {
    const char *model_identifier;
    /* after the parameters are checked, at fmi2ExitInitializationMode: build the unit's state from the
       resources and publish the outputs at the start time; 0 or -1 with a message in err */
    int (*initialise)(Instance *, char *err, size_t size);
    /* advance from t to t + h; 0 or -1 with a message */
    int (*step)(Instance *, double t, double h, char *err, size_t size);
    void (*release)(Instance *);
} UnitOps;

extern const UnitOps flapfoil_unit;

/* the unit's dynamic state: everything the next steps depend on besides the variables' values (FMU states
   copy it as bytes); set by the unit's initialise */
void ff_set_dynamic_state(Instance *, void *state, size_t size);
/* the unit's private data (not part of an FMU state: caches that are rebuilt from the dynamic state) */
void ff_set_unit_data(Instance *, void *data);
void *ff_unit_data(Instance *);
/* called after an FMU state was restored */
void ff_set_restore_hook(Instance *, void (*hook)(Instance *));

const Table *ff_table(Instance *, const char *name, int rows, int cols, char *err, size_t size);
/* a scalar of the resources (a 1 x 1 table); NaN and a message when missing */
double ff_scalar(Instance *, const char *name, char *err, size_t size);
/* the index of a variable by name (-1 if none): ff_real / ff_set_real use it */
int ff_variable(Instance *, const char *name);
double ff_real(Instance *, int index);
void ff_set_real(Instance *, int index, double value);
int ff_integer(Instance *, int index);
void ff_log(Instance *, int status, const char *format, ...);
/* x as Python's repr writes it (the pythonfmu FMUs' messages), into out */
const char *ff_repr(double x, char *out, size_t size);

/* Ramped wave sums s_j(t) = r(t) Re sum_i c_ij exp(i w_e,i t) at t = k h, a block of steps at a time from the
   exact phasors exp(i w_e t_b) at each block's start: the algorithm of models/waves.py WaveSumsOnSteps (the
   test checks the two against each other through the FMUs' outputs). */
typedef struct {
    int n, m, block;
    const double *omega_e;  /* n */
    const double *c_re, *c_im; /* n x m */
    double ramp_duration;
    double h;              /* the grid's step, 0 before the first step */
    double *step_re, *step_im; /* (block + 1) x n: exp(i w_e j h) */
    double *pc_re, *pc_im;     /* n x m: exp(i w_e t_b) c */
    double *values;            /* (block + 1) x m */
    long current;              /* block in values, -1 none */
} WaveSums;

int ff_wave_sums_init(WaveSums *, const Table *omega_e, const Table *c_re, const Table *c_im, double ramp_duration);
void ff_wave_sums_free(WaveSums *);
double ff_ramp(double ramp_duration, double t);
/* the grid step for a master's step (the first seen, kept while later ones are within 1e-9 s) */
double ff_wave_sums_grid_step(WaveSums *, double step);
/* the sums at t evaluated directly into out (m values) */
void ff_wave_sums_at(const WaveSums *, double t, double *out);
/* the row of the sums at t when t is on the grid of step (the next row: the step after), NULL otherwise */
const double *ff_wave_sums_on_grid(WaveSums *, double t, double step);

#endif
