/* What every native flapfoil FMU shares (see flapfoil_fmu.h): FMI 2.0 co-simulation functions, variables,
   value checks, FMU states, the resources reader and the wave sums.

   Statuses as the pythonfmu FMUs' (fmus/fmu_support.py):
   - a non-finite value set is not stored (the variable keeps its last value); the next fmi2DoStep logs an
     error naming the variable and the value and returns fmi2Error without touching the unit's state;
     setting a finite value and stepping again goes on as if nothing had happened;
   - a bad parameter (non-finite, out of its declared range, or another value than the one the FMU's tables
     were computed for at export) is logged at fmi2ExitInitializationMode and stops the unit: every later
     fmi2DoStep logs it again and returns fmi2Error; fmi2Terminate and fmi2FreeInstance work as usual;
   - an input beyond its physical range is logged once per variable with status warning, and the step is
     taken;
   - fmi2DoStep after fmi2Terminate is refused likewise. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "flapfoil_fmu.h"

#define RESOURCES_FILE "native.txt"
#define FORMAT_LINE "flapfoil-native-fmu 1"
#define WAVE_BLOCK 256

typedef struct {
    char name[64];
    unsigned vr;
    char type;       /* R real, I integer, S string */
    char causality;  /* p parameter, i input, o output, l local */
    double start_r;
    int start_i;
    char *start_s;
    int has_min, has_max, has_above;
    double min, max, above;
    int fixed;       /* the tables were computed for this value (the exported one) */
    double fixed_r;
    int fixed_i;
    char *fixed_s;
    double limit;    /* an input's physical range (0: none) */
    char *reason;
    char *unit;
} Variable;

struct Resources {
    int n_variables;
    Variable *variables;
    int n_tables;
    Table *tables;
    unsigned max_vr;
    int *by_vr;      /* max_vr + 1: variable index, -1 none */
};

/* the values of the variables and what the checks keep: an FMU state copies this and the unit's state */
typedef struct {
    int halt, terminated, initialised;
    char error[FF_MESSAGE];
    double time;
} Status;

struct Instance {
    fmi2CallbackFunctions callbacks;
    char *name;
    int logging_on;
    Resources resources;
    double *real;     /* per variable (index) */
    int *integer;
    char **string;
    int *rejected;    /* a non-finite value set and not taken */
    double *rejected_value;
    int *beyond;      /* times an input was set beyond its range */
    Status status;
    void *dynamic;
    size_t dynamic_size;
    void *unit_data;
    void (*restore_hook)(Instance *);
};

/* ------------------------------------------------------------------ utilities */

static char *copy_string(const char *s)
{
    size_t n = strlen(s ? s : "") + 1;
    char *out = (char *)malloc(n);
    if (out) memcpy(out, s ? s : "", n);
    return out;
}

static const char *status_category(int status)
{
    switch (status) {
    case fmi2OK: return "logAll";
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    default: return "logStatusFatal";
    }
}

/* The message goes as the logger's format (many hosts, fmpy among them, print the format and ignore the
   arguments), its '%' doubled for those that do format it. */
static void host_log(const fmi2CallbackFunctions *callbacks, const char *name, int status, const char *text)
{
    char line[2 * FF_MESSAGE + 512], *p = line;
    char head[512];
    snprintf(head, sizeof head, "%s (%s): ", flapfoil_unit.model_identifier, name);
    for (const char *parts[2] = {head, text}, **q = parts; q < parts + 2; ++q)
        for (const char *s = *q; *s && p < line + sizeof line - 3; ++s) {
            if (*s == '%') *p++ = '%';
            *p++ = *s;
        }
    *p = 0;
    if (callbacks->logger)
        callbacks->logger(callbacks->componentEnvironment, name, (fmi2Status)status, status_category(status), line);
}

void ff_log(Instance *self, int status, const char *format, ...)
{
    char text[FF_MESSAGE + 256];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (status == fmi2OK && !self->logging_on) return;
    host_log(&self->callbacks, self->name, status, text);
}

/* x as Python's repr writes it (the shortest text that reads back as x; "1.0", "nan", "inf"), as the
   pythonfmu FMUs' messages do */
static const char *repr(double x, char *out, size_t size)
{
    if (isnan(x)) { snprintf(out, size, "nan"); return out; }
    if (isinf(x)) { snprintf(out, size, x > 0 ? "inf" : "-inf"); return out; }
    double magnitude = fabs(x);
    if (x == 0.0 || (magnitude >= 1e-4 && magnitude < 1e16)) { /* positional, as repr writes these */
        for (int places = 1; places <= 21; ++places) {
            snprintf(out, size, "%.*f", places, x);
            if (strtod(out, NULL) == x) return out;
        }
    }
    for (int digits = 1; digits <= 17; ++digits) {
        snprintf(out, size, "%.*g", digits, x);
        if (strtod(out, NULL) == x) break;
    }
    return out;
}

const char *ff_repr(double x, char *out, size_t size) { return repr(x, out, size); }

static void stop(Instance *self, const char *message)
{
    if (!self->status.error[0]) snprintf(self->status.error, sizeof self->status.error, "%s", message);
    self->status.halt = 1;
    ff_log(self, fmi2Error, "%s", message);
}

/* ------------------------------------------------------------------ resources */

static void free_resources(Resources *r)
{
    for (int i = 0; i < r->n_variables; ++i) {
        free(r->variables[i].start_s);
        free(r->variables[i].fixed_s);
        free(r->variables[i].reason);
        free(r->variables[i].unit);
    }
    for (int i = 0; i < r->n_tables; ++i) free(r->tables[i].values);
    free(r->variables);
    free(r->tables);
    free(r->by_vr);
    memset(r, 0, sizeof *r);
}

/* "%XX" escapes in a string value (a space, a percent sign, a line end or a non-ASCII byte) */
static char *unescape(const char *s)
{
    char *out = (char *)malloc(strlen(s) + 1), *p = out;
    if (!out) return NULL;
    while (*s) {
        if (s[0] == '%' && isxdigit((unsigned char)s[1]) && isxdigit((unsigned char)s[2])) {
            char hex[3] = {s[1], s[2], 0};
            *p++ = (char)strtol(hex, NULL, 16);
            s += 3;
        } else {
            *p++ = *s++;
        }
    }
    *p = 0;
    return out;
}

static Variable *find_variable(Resources *r, const char *name)
{
    for (int i = 0; i < r->n_variables; ++i)
        if (strcmp(r->variables[i].name, name) == 0) return &r->variables[i];
    return NULL;
}

static int parse_optional(const char *text, int *has, double *value)
{
    if (strcmp(text, "-") == 0) { *has = 0; return 0; }
    char *end;
    *value = strtod(text, &end);
    *has = 1;
    return *end ? -1 : 0;
}

/* One record a line, words separated by single spaces (docs/interoperability.md):
     variable NAME VR TYPE CAUSALITY START UNIT
     range NAME MIN MAX ABOVE          ("-": none)
     fixed NAME VALUE                  (the value the tables were computed for)
     limit NAME LIMIT REASON...
     table NAME ROWS COLS V...         (row by row)
   Numbers are C99 hexadecimal floats (exact); a string value is '=' and the string, %XX-escaped. */
static int read_resources(Resources *r, const char *folder, char *err, size_t size)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", folder, RESOURCES_FILE);
    FILE *f = fopen(path, "rb");
    if (!f) { snprintf(err, size, "cannot open %s: %s", path, strerror(errno)); return -1; }
    fseek(f, 0, SEEK_END);
    long length = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *text = (char *)malloc((size_t)length + 1);
    if (!text || fread(text, 1, (size_t)length, f) != (size_t)length) {
        fclose(f);
        free(text);
        snprintf(err, size, "cannot read %s", path);
        return -1;
    }
    fclose(f);
    text[length] = 0;
    int lines = 0;
    for (long i = 0; i < length; ++i) lines += text[i] == '\n';
    r->variables = (Variable *)calloc((size_t)lines + 1, sizeof(Variable));
    r->tables = (Table *)calloc((size_t)lines + 1, sizeof(Table));
    int status = 0, number = 0;
    char *save = text;
    for (char *line = text; line && *line && status == 0; line = save) {
        char *end = strchr(line, '\n');
        save = end ? end + 1 : NULL;
        if (end) *end = 0;
        ++number;
        if (number == 1) {
            if (strcmp(line, FORMAT_LINE) != 0) {
                snprintf(err, size, "%s: not a native flapfoil FMU's resources (expected the line '%s')", path,
                         FORMAT_LINE);
                status = -1;
            }
            continue;
        }
        char *word[8] = {0};
        int n = 0;
        char *p = line;
        while (n < 8 && p) {
            word[n++] = p;
            p = strchr(p, ' ');
            if (p) *p++ = 0;
            if (n == 4 && strcmp(word[0], "table") == 0) { word[n++] = p; break; }
            if (n == 3 && strcmp(word[0], "limit") == 0) { word[n++] = p; break; }
        }
        if (strcmp(word[0], "variable") == 0 && n >= 7) {
            Variable *v = &r->variables[r->n_variables++];
            snprintf(v->name, sizeof v->name, "%s", word[1]);
            v->vr = (unsigned)strtoul(word[2], NULL, 10);
            v->type = word[3][0];
            v->causality = word[4][0];
            if (v->type == 'R') v->start_r = strtod(word[5], NULL);
            else if (v->type == 'I') v->start_i = (int)strtol(word[5], NULL, 10);
            else v->start_s = unescape(word[5] + (word[5][0] == '='));
            v->unit = unescape(word[6]);
            if (v->vr > r->max_vr) r->max_vr = v->vr;
        } else if (strcmp(word[0], "range") == 0 && n >= 5) {
            Variable *v = find_variable(r, word[1]);
            if (!v || parse_optional(word[2], &v->has_min, &v->min) || parse_optional(word[3], &v->has_max, &v->max)
                || parse_optional(word[4], &v->has_above, &v->above)) status = -1;
        } else if (strcmp(word[0], "fixed") == 0 && n >= 3) {
            Variable *v = find_variable(r, word[1]);
            if (!v) status = -1;
            else v->fixed = 1;
            if (!v) break;
            if (v->type == 'R') v->fixed_r = strtod(word[2], NULL);
            else if (v->type == 'I') v->fixed_i = (int)strtol(word[2], NULL, 10);
            else v->fixed_s = unescape(word[2] + (word[2][0] == '='));
        } else if (strcmp(word[0], "limit") == 0 && n >= 4 && word[3]) {
            Variable *v = find_variable(r, word[1]);
            if (!v) status = -1;
            if (!v) break;
            v->limit = strtod(word[2], NULL);
            v->reason = unescape(word[3]);
        } else if (strcmp(word[0], "table") == 0 && n >= 5 && word[4]) {
            Table *t = &r->tables[r->n_tables++];
            snprintf(t->name, sizeof t->name, "%s", word[1]);
            t->rows = atoi(word[2]);
            t->cols = atoi(word[3]);
            size_t count = (size_t)t->rows * (size_t)t->cols;
            t->values = (double *)malloc((count ? count : 1) * sizeof(double));
            char *q = word[4];
            for (size_t k = 0; k < count && status == 0; ++k) {
                char *after;
                t->values[k] = strtod(q, &after);
                if (after == q) status = -1;
                q = after;
            }
        } else {
            status = -1;
        }
        if (status) snprintf(err, size, "%s: line %d is not a record of the format", path, number);
    }
    if (status && !err[0]) snprintf(err, size, "%s: line %d names a variable the file does not declare", path, number);
    free(text);
    if (status == 0) {
        r->by_vr = (int *)malloc(((size_t)r->max_vr + 1) * sizeof(int));
        for (unsigned k = 0; k <= r->max_vr; ++k) r->by_vr[k] = -1;
        for (int i = 0; i < r->n_variables; ++i) r->by_vr[r->variables[i].vr] = i;
    }
    return status;
}

const Table *ff_table(Instance *self, const char *name, int rows, int cols, char *err, size_t size)
{
    for (int i = 0; i < self->resources.n_tables; ++i) {
        Table *t = &self->resources.tables[i];
        if (strcmp(t->name, name) == 0) {
            if ((rows >= 0 && t->rows != rows) || (cols >= 0 && t->cols != cols)) {
                snprintf(err, size, "resources: table %s is %d x %d; expected %d x %d", name, t->rows, t->cols,
                         rows, cols);
                return NULL;
            }
            return t;
        }
    }
    snprintf(err, size, "resources: no table %s", name);
    return NULL;
}

double ff_scalar(Instance *self, const char *name, char *err, size_t size)
{
    const Table *t = ff_table(self, name, 1, 1, err, size);
    return t ? t->values[0] : NAN;
}

int ff_variable(Instance *self, const char *name)
{
    Variable *v = find_variable(&self->resources, name);
    return v ? (int)(v - self->resources.variables) : -1;
}

double ff_real(Instance *self, int index) { return self->real[index]; }
void ff_set_real(Instance *self, int index, double value) { self->real[index] = value; }
int ff_integer(Instance *self, int index) { return self->integer[index]; }
void ff_set_dynamic_state(Instance *self, void *state, size_t size) { self->dynamic = state; self->dynamic_size = size; }
void ff_set_unit_data(Instance *self, void *data) { self->unit_data = data; }
void *ff_unit_data(Instance *self) { return self->unit_data; }
void ff_set_restore_hook(Instance *self, void (*hook)(Instance *)) { self->restore_hook = hook; }

/* ------------------------------------------------------------------ wave sums */

double ff_ramp(double ramp_duration, double t)
{
    /* models/waves.py WaveComponents.ramp for a float */
    if (t >= ramp_duration) return 1.0;
    return 0.5 * (1.0 - cos(FF_PI * (t > 0.0 ? t : 0.0) / ramp_duration));
}

static double ramp_of_array(double ramp_duration, double t)
{
    /* the same ramp as numpy evaluates it on an array of times (WaveComponents.ramp) */
    if (ramp_duration <= 0) return 1.0;
    double s = t / ramp_duration;
    s = s < 0.0 ? 0.0 : s > 1.0 ? 1.0 : s;
    return 0.5 * (1.0 - cos(FF_PI * s));
}

int ff_wave_sums_init(WaveSums *w, const Table *omega_e, const Table *c_re, const Table *c_im, double ramp_duration)
{
    memset(w, 0, sizeof *w);
    w->n = omega_e->rows * omega_e->cols;
    w->m = c_re->cols;
    w->block = WAVE_BLOCK;
    w->omega_e = omega_e->values;
    w->c_re = c_re->values;
    w->c_im = c_im->values;
    w->ramp_duration = ramp_duration;
    w->current = -1;
    size_t steps = (size_t)(w->block + 1) * (size_t)w->n, cells = (size_t)w->n * (size_t)w->m;
    w->step_re = (double *)malloc(steps * sizeof(double));
    w->step_im = (double *)malloc(steps * sizeof(double));
    w->pc_re = (double *)malloc(cells * sizeof(double));
    w->pc_im = (double *)malloc(cells * sizeof(double));
    w->values = (double *)malloc((size_t)(w->block + 1) * (size_t)w->m * sizeof(double));
    return (w->step_re && w->step_im && w->pc_re && w->pc_im && w->values) ? 0 : -1;
}

void ff_wave_sums_free(WaveSums *w)
{
    free(w->step_re);
    free(w->step_im);
    free(w->pc_re);
    free(w->pc_im);
    free(w->values);
    memset(w, 0, sizeof *w);
}

double ff_wave_sums_grid_step(WaveSums *w, double step)
{
    if (w->h == 0.0 || fabs(step - w->h) > 1e-9) {
        w->h = step;
        for (int j = 0; j <= w->block; ++j) {
            double m = (double)j * w->h;
            for (int i = 0; i < w->n; ++i) {
                double a = m * w->omega_e[i];
                w->step_re[(size_t)j * w->n + i] = cos(a);
                w->step_im[(size_t)j * w->n + i] = sin(a);
            }
        }
        w->current = -1;
    }
    return w->h;
}

void ff_wave_sums_at(const WaveSums *w, double t, double *out)
{
    double r = ff_ramp(w->ramp_duration, t);
    for (int j = 0; j < w->m; ++j) out[j] = 0.0;
    for (int i = 0; i < w->n; ++i) {
        double a = w->omega_e[i] * t, er = cos(a), ei = sin(a);
        for (int j = 0; j < w->m; ++j) {
            size_t k = (size_t)i * w->m + j;
            out[j] += er * w->c_re[k] - ei * w->c_im[k];
        }
    }
    for (int j = 0; j < w->m; ++j) out[j] *= r;
}

static void block_sums(WaveSums *w, long b)
{
    double t_b = (double)b * (double)w->block * w->h;
    for (int i = 0; i < w->n; ++i) {
        double a = w->omega_e[i] * t_b, pr = cos(a), pi = sin(a);
        for (int j = 0; j < w->m; ++j) {
            size_t k = (size_t)i * w->m + j;
            w->pc_re[k] = pr * w->c_re[k] - pi * w->c_im[k];
            w->pc_im[k] = pr * w->c_im[k] + pi * w->c_re[k];
        }
    }
    for (int row = 0; row <= w->block; ++row) {
        double *out = w->values + (size_t)row * w->m;
        const double *sr = w->step_re + (size_t)row * w->n, *si = w->step_im + (size_t)row * w->n;
        for (int j = 0; j < w->m; ++j) out[j] = 0.0;
        for (int i = 0; i < w->n; ++i)
            for (int j = 0; j < w->m; ++j) {
                size_t k = (size_t)i * w->m + j;
                out[j] += sr[i] * w->pc_re[k] - si[i] * w->pc_im[k];
            }
        double r = ramp_of_array(w->ramp_duration, t_b + (double)row * w->h);
        for (int j = 0; j < w->m; ++j) out[j] *= r;
    }
    w->current = b;
}

const double *ff_wave_sums_on_grid(WaveSums *w, double t, double step)
{
    if (step <= 0) return NULL;
    double h = ff_wave_sums_grid_step(w, step);
    double kd = nearbyint(t / h); /* Python's round(): half to even, as nearbyint in the default mode */
    double scale = fabs(t) > 1.0 ? fabs(t) : 1.0;
    if (kd < 0 || fabs(t - kd * h) > 1e-9 * scale) return NULL;
    long k = (long)kd, b = k / w->block, m = k % w->block;
    if (w->current != b) block_sums(w, b);
    return w->values + (size_t)m * w->m;
}

/* ------------------------------------------------------------------ instances */

static void set_starts(Instance *self)
{
    Resources *r = &self->resources;
    for (int i = 0; i < r->n_variables; ++i) {
        Variable *v = &r->variables[i];
        self->real[i] = v->start_r;
        self->integer[i] = v->start_i;
        free(self->string[i]);
        self->string[i] = copy_string(v->start_s);
        self->rejected[i] = 0;
        self->beyond[i] = 0;
    }
    memset(&self->status, 0, sizeof self->status);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)visible;
    (void)fmuGUID;
    if (!functions || !functions->logger) return NULL;
    const char *name = instanceName ? instanceName : "";
    if (fmuType != fmi2CoSimulation) {
        host_log(functions, name, fmi2Error, "fmi2Instantiate: this FMU is co-simulation only");
        return NULL;
    }
    Instance *self = (Instance *)calloc(1, sizeof(Instance));
    if (!self) return NULL;
    memcpy((void *)&self->callbacks, functions, sizeof self->callbacks);
    self->name = copy_string(name);
    self->logging_on = loggingOn;
    char folder[4096], err[FF_MESSAGE] = "";
    const char *location = fmuResourceLocation ? fmuResourceLocation : "";
    /* file:///path, file:/path or a plain path; %XX escapes decoded */
    if (strncmp(location, "file://", 7) == 0) location += 7;
    else if (strncmp(location, "file:", 5) == 0) location += 5;
    char *decoded = unescape(location);
    snprintf(folder, sizeof folder, "%s", decoded ? decoded : "");
    free(decoded);
#ifdef _WIN32
    /* file:///C:/dir: drop the slash before the drive letter */
    if (folder[0] == '/' && folder[1] && folder[2] == ':') memmove(folder, folder + 1, strlen(folder));
#endif
    if (read_resources(&self->resources, folder, err, sizeof err) != 0) {
        char message[2 * FF_MESSAGE];
        snprintf(message, sizeof message, "fmi2Instantiate: fmuResourceLocation %s: %s",
                 fmuResourceLocation ? fmuResourceLocation : "(NULL)", err);
        host_log(functions, name, fmi2Error, message);
        free_resources(&self->resources);
        free(self->name);
        free(self);
        return NULL;
    }
    int n = self->resources.n_variables;
    self->real = (double *)calloc((size_t)n + 1, sizeof(double));
    self->integer = (int *)calloc((size_t)n + 1, sizeof(int));
    self->string = (char **)calloc((size_t)n + 1, sizeof(char *));
    self->rejected = (int *)calloc((size_t)n + 1, sizeof(int));
    self->rejected_value = (double *)calloc((size_t)n + 1, sizeof(double));
    self->beyond = (int *)calloc((size_t)n + 1, sizeof(int));
    set_starts(self);
    return self;
}

static void release_unit(Instance *self)
{
    if (flapfoil_unit.release) flapfoil_unit.release(self);
    self->dynamic = NULL;
    self->dynamic_size = 0;
    self->unit_data = NULL;
    self->restore_hook = NULL;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *self = (Instance *)c;
    if (!self) return;
    release_unit(self);
    for (int i = 0; i < self->resources.n_variables; ++i) free(self->string[i]);
    free(self->real);
    free(self->integer);
    free(self->string);
    free(self->rejected);
    free(self->rejected_value);
    free(self->beyond);
    free_resources(&self->resources);
    free(self->name);
    free(self);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[])
{
    (void)n;
    (void)categories;
    ((Instance *)c)->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    ((Instance *)c)->status.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

static void describe_range(const Variable *v, char *out, size_t size)
{
    /* fmus/fmu_support.py _describe_range */
    if (v->has_above && v->has_max) snprintf(out, size, "expected > %g and <= %g", v->above, v->max);
    else if (v->has_above) snprintf(out, size, "expected > %g", v->above);
    else if (v->has_min && v->has_max) snprintf(out, size, "expected between %g and %g", v->min, v->max);
    else if (v->has_min) snprintf(out, size, "expected >= %g", v->min);
    else if (v->has_max) snprintf(out, size, "expected <= %g", v->max);
    else snprintf(out, size, "expected a finite number");
}

static const char *unit_suffix(const Variable *v, char *out, size_t size)
{
    if (!v->unit || !v->unit[0] || strcmp(v->unit, "1") == 0) out[0] = 0;
    else snprintf(out, size, " %s", v->unit);
    return out;
}

static void append(char *buffer, size_t size, const char *text)
{
    size_t used = strlen(buffer);
    if (used + 3 < size) snprintf(buffer + used, size - used, "%s%s", used ? "; " : "", text);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *self = (Instance *)c;
    Resources *r = &self->resources;
    char problems[FF_MESSAGE] = "", item[1024], range[256], unit[64], a[40], b[40];
    for (int i = 0; i < r->n_variables; ++i) {
        Variable *v = &r->variables[i];
        if (v->causality != 'p') continue;
        if (self->rejected[i]) {
            describe_range(v, range, sizeof range);
            snprintf(item, sizeof item, "%s = %s%s: expected a finite number%s%s%s", v->name,
                     repr(self->rejected_value[i], a, sizeof a), unit_suffix(v, unit, sizeof unit), v->has_min || v->has_max
                     || v->has_above ? " (" : "", v->has_min || v->has_max || v->has_above ? range : "",
                     v->has_min || v->has_max || v->has_above ? ")" : "");
            append(problems, sizeof problems, item);
            continue;
        }
        if (v->type == 'R' && (v->has_min || v->has_max || v->has_above)) {
            double x = self->real[i];
            if (!(isfinite(x) && (!v->has_min || x >= v->min) && (!v->has_max || x <= v->max)
                  && (!v->has_above || x > v->above))) {
                describe_range(v, range, sizeof range);
                snprintf(item, sizeof item, "%s = %s%s: %s", v->name, repr(x, a, sizeof a),
                         unit_suffix(v, unit, sizeof unit), range);
                append(problems, sizeof problems, item);
            }
        }
    }
    if (!problems[0]) { /* the values the tables were computed for */
        for (int i = 0; i < r->n_variables; ++i) {
            Variable *v = &r->variables[i];
            if (!v->fixed) continue;
            int same = v->type == 'R' ? self->real[i] == v->fixed_r
                     : v->type == 'I' ? self->integer[i] == v->fixed_i
                     : strcmp(self->string[i] ? self->string[i] : "", v->fixed_s ? v->fixed_s : "") == 0;
            if (same) continue;
            if (v->type == 'R')
                snprintf(item, sizeof item, "%s = %s%s: this native FMU's tables were computed at export for "
                         "%s; export again with the value wanted", v->name, repr(self->real[i], a, sizeof a),
                         unit_suffix(v, unit, sizeof unit), repr(v->fixed_r, b, sizeof b));
            else if (v->type == 'I')
                snprintf(item, sizeof item, "%s = %d: this native FMU's tables were computed at export for %d; "
                         "export again with the value wanted", v->name, self->integer[i], v->fixed_i);
            else
                snprintf(item, sizeof item, "%s = '%s': this native FMU's tables were computed at export for '%s'; "
                         "export again with the value wanted", v->name, self->string[i], v->fixed_s);
            append(problems, sizeof problems, item);
        }
    }
    char message[FF_MESSAGE + 64];
    if (problems[0]) {
        snprintf(message, sizeof message, "fmi2ExitInitializationMode: %s", problems);
        stop(self, message);
        return fmi2OK; /* as the pythonfmu FMUs: the unit stops, every later doStep is refused */
    }
    char err[FF_MESSAGE] = "";
    if (flapfoil_unit.initialise(self, err, sizeof err) != 0) {
        snprintf(message, sizeof message, "fmi2ExitInitializationMode: %s", err);
        stop(self, message);
        return fmi2OK;
    }
    self->status.initialised = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *self = (Instance *)c;
    self->status.terminated = 1;
    self->status.halt = 1;
    for (int i = 0; i < self->resources.n_variables; ++i)
        if (self->beyond[i])
            ff_log(self, fmi2Warning, "input %s was seen beyond +/-%.4g in %d fmi2SetReal calls",
                   self->resources.variables[i].name, self->resources.variables[i].limit, self->beyond[i]);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *self = (Instance *)c;
    release_unit(self);
    set_starts(self);
    return fmi2OK;
}

static int halted(Instance *self)
{
    for (int i = 0; i < self->resources.n_variables; ++i)
        if (self->rejected[i]) return 1;
    return self->status.error[0] || self->status.terminated;
}

static Variable *variable_of(Instance *self, fmi2ValueReference vr, char type, int *index)
{
    Resources *r = &self->resources;
    if (vr > r->max_vr || r->by_vr[vr] < 0) return NULL;
    *index = r->by_vr[vr];
    Variable *v = &r->variables[*index];
    return v->type == type ? v : NULL;
}

static fmi2Status bad_reference(Instance *self, const char *call, fmi2ValueReference vr, const char *type)
{
    char message[256];
    snprintf(message, sizeof message, "%s: valueReference %u is not a %s variable of this FMU", call, (unsigned)vr,
             type);
    ff_log(self, fmi2Error, "%s", message);
    return fmi2Error;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *self = (Instance *)c;
    for (size_t k = 0; k < nvr; ++k) {
        int i;
        if (!variable_of(self, vr[k], 'R', &i)) return bad_reference(self, "fmi2GetReal", vr[k], "Real");
        value[k] = self->real[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *self = (Instance *)c;
    for (size_t k = 0; k < nvr; ++k) {
        int i;
        if (!variable_of(self, vr[k], 'I', &i)) return bad_reference(self, "fmi2GetInteger", vr[k], "Integer");
        value[k] = self->integer[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    (void)value;
    return nvr ? bad_reference((Instance *)c, "fmi2GetBoolean", vr[0], "Boolean") : fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    Instance *self = (Instance *)c;
    for (size_t k = 0; k < nvr; ++k) {
        int i;
        if (!variable_of(self, vr[k], 'S', &i)) return bad_reference(self, "fmi2GetString", vr[k], "String");
        value[k] = self->string[i];
    }
    return fmi2OK;
}

static int settable(Instance *self, Variable *v, const char *call)
{
    if (v->causality == 'p' && self->status.initialised) {
        ff_log(self, fmi2Error, "%s: %s is a fixed parameter: it is set before fmi2ExitInitializationMode", call,
               v->name);
        return 0;
    }
    if (v->causality != 'p' && v->causality != 'i') {
        ff_log(self, fmi2Error, "%s: %s cannot be set: it is an output", call, v->name);
        return 0;
    }
    return 1;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *self = (Instance *)c;
    char unit[64], a[40];
    for (size_t k = 0; k < nvr; ++k) {
        int i;
        Variable *v = variable_of(self, vr[k], 'R', &i);
        if (!v) return bad_reference(self, "fmi2SetReal", vr[k], "Real");
        if (!settable(self, v, "fmi2SetReal")) return fmi2Error;
        double x = value[k];
        if (!isfinite(x)) { /* not taken: the next doStep is refused, naming it */
            self->rejected[i] = 1;
            self->rejected_value[i] = x;
            continue;
        }
        self->real[i] = x;
        self->rejected[i] = 0;
        if (v->limit > 0 && fabs(x) > v->limit && self->beyond[i]++ == 0)
            ff_log(self, fmi2Warning, "input %s = %s%s is beyond +/-%.4g (%s); the step is taken (logged once per "
                   "variable; fmi2Terminate logs how often it was seen)", v->name, repr(x, a, sizeof a),
                   unit_suffix(v, unit, sizeof unit), v->limit, v->reason ? v->reason : "");
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    Instance *self = (Instance *)c;
    for (size_t k = 0; k < nvr; ++k) {
        int i;
        Variable *v = variable_of(self, vr[k], 'I', &i);
        if (!v) return bad_reference(self, "fmi2SetInteger", vr[k], "Integer");
        if (!settable(self, v, "fmi2SetInteger")) return fmi2Error;
        self->integer[i] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    (void)value;
    return nvr ? bad_reference((Instance *)c, "fmi2SetBoolean", vr[0], "Boolean") : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    Instance *self = (Instance *)c;
    for (size_t k = 0; k < nvr; ++k) {
        int i;
        Variable *v = variable_of(self, vr[k], 'S', &i);
        if (!v) return bad_reference(self, "fmi2SetString", vr[k], "String");
        if (!settable(self, v, "fmi2SetString")) return fmi2Error;
        free(self->string[i]);
        self->string[i] = copy_string(value[k]);
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    Instance *self = (Instance *)c;
    double t = currentCommunicationPoint;
    if (halted(self)) {
        char why[FF_MESSAGE] = "";
        if (self->status.error[0]) {
            snprintf(why, sizeof why, "the unit stopped after an error: %s", self->status.error);
        } else if (self->status.terminated) {
            snprintf(why, sizeof why, "fmi2Terminate was called");
        } else {
            for (int i = 0; i < self->resources.n_variables; ++i)
                if (self->rejected[i]) {
                    char item[256];
                    char a[40];
                    snprintf(item, sizeof item, "%s = %s: expected a finite number", self->resources.variables[i].name,
                             repr(self->rejected_value[i], a, sizeof a));
                    append(why, sizeof why, item);
                }
            size_t used = strlen(why);
            snprintf(why + used, sizeof why - used, " (the value was not taken and the unit's state is as it was: "
                     "set a finite value and step again)");
        }
        ff_log(self, fmi2Error, "fmi2DoStep at t = %.6g s refused: %s", t, why);
        return fmi2Error;
    }
    if (!self->status.initialised) {
        ff_log(self, fmi2Error, "fmi2DoStep at t = %.6g s refused: fmi2ExitInitializationMode was not called", t);
        return fmi2Error;
    }
    char err[FF_MESSAGE] = "", message[FF_MESSAGE + 64];
    if (flapfoil_unit.step(self, t, communicationStepSize, err, sizeof err) != 0) {
        snprintf(message, sizeof message, "fmi2DoStep at t = %.6g s: %s", t, err);
        stop(self, message);
        return fmi2Error;
    }
    self->status.time = t + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

static fmi2Status no_status(fmi2Component c, const char *call)
{
    ff_log((Instance *)c, fmi2Discard, "%s: this FMU's steps are never asynchronous", call);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{ (void)s; (void)value; return no_status(c, "fmi2GetStatus"); }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *self = (Instance *)c;
    if (s == fmi2LastSuccessfulTime) { *value = self->status.time; return fmi2OK; }
    return no_status(c, "fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{ (void)s; (void)value; return no_status(c, "fmi2GetIntegerStatus"); }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *self = (Instance *)c;
    if (s == fmi2Terminated) { *value = (fmi2Boolean)(self->status.error[0] || self->status.terminated); return fmi2OK; }
    return no_status(c, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{ (void)s; (void)value; return no_status(c, "fmi2GetStringStatus"); }

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    ff_log((Instance *)c, fmi2Error, "fmi2SetRealInputDerivatives: this FMU does not interpolate its inputs");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    ff_log((Instance *)c, fmi2Error, "fmi2GetRealOutputDerivatives: this FMU gives no output derivatives");
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    ff_log((Instance *)c, fmi2Error, "fmi2GetDirectionalDerivative: this FMU gives no directional derivatives");
    return fmi2Error;
}

/* ------------------------------------------------------------------ FMU states */

/* A state is one block: a header, then the variables' reals, integers, rejected flags and values, the
   status, the unit's dynamic state, then the strings (each with its length). */
typedef struct {
    char magic[16];
    size_t size, n_variables, dynamic_size;
} StateHeader;

#define STATE_MAGIC "flapfoil-state1"

static size_t state_size(Instance *self)
{
    size_t n = (size_t)self->resources.n_variables, size = sizeof(StateHeader)
        + n * (sizeof(double) * 2 + sizeof(int) * 3) + sizeof(Status) + self->dynamic_size;
    for (size_t i = 0; i < n; ++i) size += sizeof(size_t) + strlen(self->string[i] ? self->string[i] : "") + 1;
    return size;
}

static void write_state(Instance *self, unsigned char *out, size_t size)
{
    size_t n = (size_t)self->resources.n_variables;
    StateHeader h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, STATE_MAGIC, sizeof STATE_MAGIC);
    h.size = size;
    h.n_variables = n;
    h.dynamic_size = self->dynamic_size;
    unsigned char *p = out;
#define PUT(src, bytes) do { memcpy(p, (src), (bytes)); p += (bytes); } while (0)
    PUT(&h, sizeof h);
    PUT(self->real, n * sizeof(double));
    PUT(self->rejected_value, n * sizeof(double));
    PUT(self->integer, n * sizeof(int));
    PUT(self->rejected, n * sizeof(int));
    PUT(self->beyond, n * sizeof(int));
    PUT(&self->status, sizeof(Status));
    if (self->dynamic_size) PUT(self->dynamic, self->dynamic_size);
    for (size_t i = 0; i < n; ++i) {
        const char *s = self->string[i] ? self->string[i] : "";
        size_t length = strlen(s) + 1;
        PUT(&length, sizeof length);
        PUT(s, length);
    }
#undef PUT
}

static fmi2Status read_state(Instance *self, const unsigned char *in, size_t size, const char *call)
{
    StateHeader h;
    size_t n = (size_t)self->resources.n_variables;
    if (size < sizeof h) goto bad;
    memcpy(&h, in, sizeof h);
    if (memcmp(h.magic, STATE_MAGIC, sizeof STATE_MAGIC) != 0 || h.size != size || h.n_variables != n
        || h.dynamic_size != self->dynamic_size) goto bad;
    const unsigned char *p = in + sizeof h, *end = in + size;
#define GET(dst, bytes) do { memcpy((dst), p, (bytes)); p += (bytes); } while (0)
    GET(self->real, n * sizeof(double));
    GET(self->rejected_value, n * sizeof(double));
    GET(self->integer, n * sizeof(int));
    GET(self->rejected, n * sizeof(int));
    GET(self->beyond, n * sizeof(int));
    GET(&self->status, sizeof(Status));
    if (self->dynamic_size) GET(self->dynamic, self->dynamic_size);
    for (size_t i = 0; i < n; ++i) {
        size_t length;
        if (p + sizeof length > end) goto bad;
        GET(&length, sizeof length);
        if (p + length > end || length == 0 || p[length - 1] != 0) goto bad;
        free(self->string[i]);
        self->string[i] = copy_string((const char *)p);
        p += length;
    }
#undef GET
    if (self->restore_hook) self->restore_hook(self);
    return fmi2OK;
bad:
    ff_log(self, fmi2Error, "%s: not a state of this instance (saved from another FMU, or before "
           "fmi2ExitInitializationMode while this one is initialised, or the other way round)", call);
    return fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    Instance *self = (Instance *)c;
    size_t size = state_size(self);
    unsigned char *block = *state ? (unsigned char *)*state : NULL;
    if (block) { /* reuse the host's state when its size fits */
        StateHeader h;
        memcpy(&h, block, sizeof h);
        if (h.size != size) { free(block); block = NULL; }
    }
    if (!block) block = (unsigned char *)malloc(size);
    if (!block) { ff_log(self, fmi2Error, "fmi2GetFMUstate: out of memory"); return fmi2Error; }
    write_state(self, block, size);
    *state = block;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    StateHeader h;
    if (!state) { ff_log((Instance *)c, fmi2Error, "fmi2SetFMUstate: the state is NULL"); return fmi2Error; }
    memcpy(&h, state, sizeof h);
    return read_state((Instance *)c, (const unsigned char *)state, h.size, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    (void)c;
    if (state) { free(*state); *state = NULL; }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    (void)c;
    StateHeader h;
    memcpy(&h, state, sizeof h);
    *size = h.size;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    StateHeader h;
    memcpy(&h, state, sizeof h);
    if (size < h.size) {
        ff_log((Instance *)c, fmi2Error, "fmi2SerializeFMUstate: %lu bytes given, the state has %lu", (unsigned long)size, (unsigned long)h.size);
        return fmi2Error;
    }
    memcpy(bytes, state, h.size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    Instance *self = (Instance *)c;
    StateHeader h;
    if (size < sizeof h) goto bad;
    memcpy(&h, bytes, sizeof h);
    if (memcmp(h.magic, STATE_MAGIC, sizeof STATE_MAGIC) != 0 || h.size != size) goto bad;
    *state = malloc(size);
    if (!*state) return fmi2Error;
    memcpy(*state, bytes, size);
    return fmi2OK;
bad:
    ff_log(self, fmi2Error, "fmi2DeSerializeFMUstate: %lu bytes that are not a state of this FMU", (unsigned long)size);
    return fmi2Error;
}
