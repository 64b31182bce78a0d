/* An FMI 3.0 Co-Simulation FMU for the importer's tests, one variable of most C types:
 *   u      Float64 input          x' = u (forward Euler over each communication step)
 *   x      Float64 output
 *   gain   Float32 parameter      y = gain * x, in single precision
 *   y      Float32 output
 *   count  Int32 output           the number of steps made
 *   even   Boolean output         count is even
 *   mode   Enumeration output     count mod 3 + 1
 *   t_end  Float64 parameter      the step that would start at or after it ends the simulation
 *                                 (terminateSimulation, with a logged reason)...
 *   early  Boolean parameter      ...or, when true, returns early there without being allowed to
 *   rows   UInt64 structural parameter (2): the size of k
 *   w      Float64 input array [3]
 *   k      Float64 parameter array [rows]
 *   z      Float64 output array [rows][3]  z[i][j] = k[i] * w[j], as of the last step
 *   scale  Int64 parameter        big = count * scale
 *   big    Int64 output
 * Its state can be got, set and serialized (the numbers of Model, copied whole).
 * Outputs depend on no input within a step. Built by tests/python/c_fmu.py against the FMI 3.0
 * headers FMPy ships. The functions a Co-Simulation master without event mode never calls are
 * exported (FMPy binds all of them) as stubs that return fmi3Error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"

#include <stddef.h>

enum { TIME, U, X, GAIN, Y, COUNT, EVEN, MODE, T_END, EARLY, ROWS, W, K, Z, SCALE, BIG, N_VR };
#define ROWS_N 2
#define COLS_N 3

/* The state is everything before `env`. */
typedef struct {
    double time, u, x, t_end;
    double w[COLS_N], k[ROWS_N], z[ROWS_N][COLS_N];
    float gain, y;
    int32_t count;
    int64_t mode, scale, big;
    bool even, early;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Model;
#define STATE_SIZE offsetof(Model, env)

fmi3GetVersionTYPE fmi3GetVersion;
fmi3InstantiateCoSimulationTYPE fmi3InstantiateCoSimulation;
fmi3FreeInstanceTYPE fmi3FreeInstance;
fmi3SetDebugLoggingTYPE fmi3SetDebugLogging;
fmi3EnterInitializationModeTYPE fmi3EnterInitializationMode;
fmi3ExitInitializationModeTYPE fmi3ExitInitializationMode;
fmi3TerminateTYPE fmi3Terminate;
fmi3ResetTYPE fmi3Reset;
fmi3DoStepTYPE fmi3DoStep;
fmi3GetFloat64TYPE fmi3GetFloat64;
fmi3SetFloat64TYPE fmi3SetFloat64;
fmi3GetFloat32TYPE fmi3GetFloat32;
fmi3SetFloat32TYPE fmi3SetFloat32;
fmi3GetInt32TYPE fmi3GetInt32;
fmi3SetInt32TYPE fmi3SetInt32;
fmi3GetInt64TYPE fmi3GetInt64;
fmi3SetInt64TYPE fmi3SetInt64;
fmi3GetUInt64TYPE fmi3GetUInt64;
fmi3GetFMUStateTYPE fmi3GetFMUState;
fmi3SetFMUStateTYPE fmi3SetFMUState;
fmi3FreeFMUStateTYPE fmi3FreeFMUState;
fmi3SerializedFMUStateSizeTYPE fmi3SerializedFMUStateSize;
fmi3SerializeFMUStateTYPE fmi3SerializeFMUState;
fmi3DeserializeFMUStateTYPE fmi3DeserializeFMUState;
fmi3GetBooleanTYPE fmi3GetBoolean;
fmi3SetBooleanTYPE fmi3SetBoolean;

const char *fmi3GetVersion(void) { return "3.0"; }

static void update(Model *m) {
    m->y = m->gain * (float)m->x;
    m->even = m->count % 2 == 0;
    m->mode = m->count % 3 + 1;
    m->big = m->count * m->scale;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                         fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t nRequired,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback intermediate) {
    (void)name; (void)token; (void)resources; (void)visible; (void)loggingOn;
    (void)earlyReturnAllowed; (void)required; (void)nRequired; (void)intermediate;
    if (eventModeUsed) return NULL; /* hasEventMode is false */
    Model *m = calloc(1, sizeof(Model));
    if (m == NULL) return NULL;
    m->gain = 1.5f;
    m->k[0] = 1.0;
    m->k[1] = 2.0;
    m->t_end = 100.0;
    m->env = env;
    m->log = log;
    update(m);
    return m;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3SetDebugLogging(fmi3Instance i, fmi3Boolean on, size_t n, const fmi3String c[]) {
    (void)i; (void)on; (void)n; (void)c;
    return fmi3OK;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tolDefined, fmi3Float64 tol,
                                       fmi3Float64 start, fmi3Boolean stopDefined, fmi3Float64 stop) {
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    ((Model *)instance)->time = start;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { update(instance); return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance instance) { (void)instance; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance instance) { (void)instance; return fmi3Error; }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetPrior;
    Model *m = instance;
    *eventHandlingNeeded = false;
    *terminateSimulation = false;
    *earlyReturn = false;
    if (t + 0.5 * h > m->t_end) {
        *lastSuccessfulTime = t;
        if (m->early) {
            *earlyReturn = true;
            return fmi3OK;
        }
        *terminateSimulation = true;
        if (m->log != NULL) {
            char text[128];
            snprintf(text, sizeof text, "t_end = %g s reached: nothing to simulate beyond it",
                     m->t_end);
            /* No LogCategories are declared, so the category is NULL, as FMI 3.0 says. */
            m->log(m->env, fmi3OK, NULL, text);
        }
        return fmi3OK;
    }
    m->x += m->u * h;
    for (int i = 0; i < ROWS_N; i++)
        for (int j = 0; j < COLS_N; j++) m->z[i][j] = m->k[i] * m->w[j];
    m->count += 1;
    m->time = t + h;
    update(m);
    *lastSuccessfulTime = t + h;
    return fmi3OK;
}

/* Get/Set of one C type: `vr` must be one of that type's references. */
#define ACCESS(Type, body)                                                                         \
    Model *m = instance;                                                                           \
    if (nValues != n) return fmi3Error;                                                            \
    for (size_t k = 0; k < n; k++) {                                                               \
        switch (vr[k]) { body default: return fmi3Error; }                                         \
    }                                                                                              \
    return fmi3OK;

/* Float64 variables, arrays included: `nValues` counts their elements. */
static double *float64(Model *m, fmi3ValueReference vr, size_t *n) {
    *n = 1;
    switch (vr) {
    case TIME: return &m->time;
    case U: return &m->u;
    case X: return &m->x;
    case T_END: return &m->t_end;
    case W: *n = COLS_N; return m->w;
    case K: *n = ROWS_N; return m->k;
    case Z: *n = ROWS_N * COLS_N; return &m->z[0][0];
    default: return NULL;
    }
}
static fmi3Status copy_float64(Model *m, const fmi3ValueReference vr[], size_t nvr, double *get,
                               const double *set, size_t nValues) {
    size_t at = 0, n;
    for (size_t k = 0; k < nvr; k++) {
        double *p = float64(m, vr[k], &n);
        if (p == NULL || at + n > nValues) return fmi3Error;
        if (set != NULL && !(vr[k] == U || vr[k] == T_END || vr[k] == W || vr[k] == K)) return fmi3Error;
        if (get != NULL) memcpy(get + at, p, n * sizeof(double));
        else memcpy(p, set + at, n * sizeof(double));
        at += n;
    }
    return at == nValues ? fmi3OK : fmi3Error;
}
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 v[], size_t nValues) {
    return copy_float64(instance, vr, n, v, NULL, nValues);
}
fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 v[], size_t nValues) {
    return copy_float64(instance, vr, n, NULL, v, nValues);
}
fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          fmi3Float32 v[], size_t nValues) {
    ACCESS(fmi3Float32, case GAIN: v[k] = m->gain; break; case Y: v[k] = m->y; break;)
}
fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float32 v[], size_t nValues) {
    ACCESS(fmi3Float32, case GAIN: m->gain = v[k]; break;)
}
fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        fmi3Int32 v[], size_t nValues) {
    ACCESS(fmi3Int32, case COUNT: v[k] = m->count; break;)
}
fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        const fmi3Int32 v[], size_t nValues) {
    (void)instance; (void)vr; (void)v;
    return n == 0 && nValues == 0 ? fmi3OK : fmi3Error;
}
fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        fmi3Int64 v[], size_t nValues) {
    ACCESS(fmi3Int64, case MODE: v[k] = m->mode; break; case SCALE: v[k] = m->scale; break;
           case BIG: v[k] = m->big; break;)
}
fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        const fmi3Int64 v[], size_t nValues) {
    ACCESS(fmi3Int64, case SCALE: m->scale = v[k]; break;)
}
fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                         fmi3UInt64 v[], size_t nValues) {
    ACCESS(fmi3UInt64, case ROWS: v[k] = ROWS_N; (void)m; break;)
}

/* The FMU state: a copy of the numbers of Model. */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state) {
    if (*state == NULL) *state = malloc(sizeof(Model));
    if (*state == NULL) return fmi3Error;
    memcpy(*state, instance, STATE_SIZE);
    return fmi3OK;
}
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state) {
    if (state == NULL) return fmi3Error;
    memcpy(instance, state, STATE_SIZE);
    return fmi3OK;
}
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state) {
    (void)instance;
    free(*state);
    *state = NULL;
    return fmi3OK;
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size) {
    (void)instance; (void)state;
    *size = STATE_SIZE;
    return fmi3OK;
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte bytes[],
                                 size_t size) {
    (void)instance;
    if (size != STATE_SIZE) return fmi3Error;
    memcpy(bytes, state, STATE_SIZE);
    return fmi3OK;
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte bytes[], size_t size,
                                   fmi3FMUState *state) {
    (void)instance;
    if (size != STATE_SIZE) return fmi3Error;
    *state = malloc(sizeof(Model));
    if (*state == NULL) return fmi3Error;
    memcpy(*state, bytes, STATE_SIZE);
    return fmi3OK;
}
fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          fmi3Boolean v[], size_t nValues) {
    ACCESS(fmi3Boolean, case EVEN: v[k] = m->even; break; case EARLY: v[k] = m->early; break;)
}
fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          const fmi3Boolean v[], size_t nValues) {
    ACCESS(fmi3Boolean, case EARLY: m->early = v[k]; break;)
}

/* Never called by a Co-Simulation master that uses no event mode and no other types;
 * exported so that every name of fmi3Functions.h resolves. */
#define STUB(name) int name(void) { return fmi3Error; }
STUB(fmi3InstantiateModelExchange) STUB(fmi3InstantiateScheduledExecution)
STUB(fmi3EnterEventMode) STUB(fmi3GetInt8) STUB(fmi3GetUInt8) STUB(fmi3GetInt16)
STUB(fmi3GetUInt16) STUB(fmi3GetUInt32) STUB(fmi3GetString)
STUB(fmi3GetBinary) STUB(fmi3GetClock) STUB(fmi3SetInt8) STUB(fmi3SetUInt8) STUB(fmi3SetInt16)
STUB(fmi3SetUInt16) STUB(fmi3SetUInt32) STUB(fmi3SetUInt64) STUB(fmi3SetString)
STUB(fmi3SetBinary) STUB(fmi3SetClock) STUB(fmi3GetNumberOfVariableDependencies)
STUB(fmi3GetVariableDependencies) STUB(fmi3GetDirectionalDerivative) STUB(fmi3GetAdjointDerivative)
STUB(fmi3EnterConfigurationMode) STUB(fmi3ExitConfigurationMode) STUB(fmi3GetIntervalDecimal)
STUB(fmi3GetIntervalFraction) STUB(fmi3GetShiftDecimal) STUB(fmi3GetShiftFraction)
STUB(fmi3SetIntervalDecimal) STUB(fmi3SetIntervalFraction) STUB(fmi3SetShiftDecimal)
STUB(fmi3SetShiftFraction) STUB(fmi3EvaluateDiscreteStates) STUB(fmi3UpdateDiscreteStates)
STUB(fmi3EnterContinuousTimeMode) STUB(fmi3CompletedIntegratorStep) STUB(fmi3SetTime)
STUB(fmi3SetContinuousStates) STUB(fmi3GetContinuousStateDerivatives)
STUB(fmi3GetEventIndicators) STUB(fmi3GetContinuousStates)
STUB(fmi3GetNominalsOfContinuousStates) STUB(fmi3GetNumberOfEventIndicators)
STUB(fmi3GetNumberOfContinuousStates) STUB(fmi3EnterStepMode) STUB(fmi3GetOutputDerivatives)
STUB(fmi3ActivateModelPartition)
