/* A Co-Simulation FMU that ends the simulation as FMI 2.0 lets an FMU do it (§4.2.3): the step
 * that would start at or after `t_end` returns fmi2Discard, and fmi2GetBooleanStatus
 * (fmi2Terminated) is then fmi2True, fmi2GetRealStatus(fmi2LastSuccessfulTime) the step's start.
 * With `terminates` = false the same step is a Discard that does not end the simulation.
 *
 * x' = u (forward Euler over each communication step), and `time` is the FMU's own clock; both
 * outputs depend on no input within a step. Written for the tests against the FMI 2.0 headers
 * FMPy ships (fmpy/c-code), built by tests/python/c_fmu.py. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum { T_END, U, X, TIME, N_REAL };
enum { TERMINATES, N_BOOLEAN };

typedef struct {
    fmi2Real real[N_REAL];
    fmi2Boolean boolean[N_BOOLEAN];
    fmi2Boolean terminated;
    fmi2Real last_successful_time;
    fmi2CallbackFunctions callbacks;
    char *name;
} Model;

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)resources; (void)visible; (void)loggingOn; (void)guid;
    if (type != fmi2CoSimulation || functions == NULL) return NULL;
    Model *m = calloc(1, sizeof(Model));
    if (m == NULL) return NULL;
    m->callbacks = *functions;
    m->name = strdup(name ? name : "");
    m->real[T_END] = 3.0;
    m->boolean[TERMINATES] = fmi2True;
    return m;
}

void fmi2FreeInstance(fmi2Component c) {
    Model *m = c;
    if (m == NULL) return;
    free(m->name);
    free(m);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Model *)c)->real[TIME] = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

#define ACCESS(Type, array, count, dir)                                                          \
    Model *m = c;                                                                                \
    for (size_t i = 0; i < nvr; i++) {                                                           \
        if (vr[i] >= count) return fmi2Error;                                                    \
        dir;                                                                                     \
    }                                                                                            \
    return fmi2OK;

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real v[]) {
    ACCESS(fmi2Real, real, N_REAL, v[i] = m->real[vr[i]])
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real v[]) {
    ACCESS(fmi2Real, real, N_REAL, m->real[vr[i]] = v[i])
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean v[]) {
    ACCESS(fmi2Boolean, boolean, N_BOOLEAN, v[i] = m->boolean[vr[i]])
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean v[]) {
    ACCESS(fmi2Boolean, boolean, N_BOOLEAN, m->boolean[vr[i]] = v[i])
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer v[]) {
    (void)c; (void)vr; (void)v; return nvr == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer v[]) {
    (void)c; (void)vr; (void)v; return nvr == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String v[]) {
    (void)c; (void)vr; (void)v; return nvr == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String v[]) {
    (void)c; (void)vr; (void)v; return nvr == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    (void)noSetPrior;
    Model *m = c;
    if (t + 0.5 * h > m->real[T_END]) {
        m->terminated = m->boolean[TERMINATES];
        m->last_successful_time = t;
        m->callbacks.logger(m->callbacks.componentEnvironment, m->name, fmi2Discard,
                            "logStatusDiscard", "t_end = %g s reached: nothing to simulate beyond it",
                            m->real[T_END]);
        return fmi2Discard;
    }
    m->real[X] += m->real[U] * h;
    m->real[TIME] = t + h;
    m->last_successful_time = t + h;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (s != fmi2Terminated) return fmi2Discard;
    *value = ((Model *)c)->terminated;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = ((Model *)c)->last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)c; (void)s; (void)value; return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)c; (void)s; (void)value; return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)c; (void)s; (void)value; return fmi2Discard;
}
fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

/* Not supported (canGetAndSetFMUstate and the derivative flags are false). */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)c; (void)s; (void)n; return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)c; (void)s; (void)b; (void)n; return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)c; (void)b; (void)n; (void)s; return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk,
                                        const fmi2Real dk[], fmi2Real du[]) {
    (void)c; (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du; return fmi2Error;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer o[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer o[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error;
}
