/* The FMI 2.0 logger callback is variadic (printf-style). Stable Rust cannot define a variadic
 * function, so this shim formats the message with vsnprintf and hands the finished string to
 * `cosim_fmi2_log_sink`, implemented in Rust (src/fmi/logger.rs). */
#include <stdarg.h>
#include <stdio.h>

typedef void *fmi2ComponentEnvironment;
typedef const char *fmi2String;
typedef int fmi2Status;

extern void cosim_fmi2_log_sink(fmi2ComponentEnvironment env, fmi2String instance_name,
                                fmi2Status status, fmi2String category, const char *message);

void cosim_fmi2_logger(fmi2ComponentEnvironment env, fmi2String instance_name, fmi2Status status,
                       fmi2String category, fmi2String message, ...) {
    char buffer[4096];
    if (message == NULL) {
        cosim_fmi2_log_sink(env, instance_name, status, category, "(null message)");
        return;
    }
    va_list args;
    va_start(args, message);
    vsnprintf(buffer, sizeof buffer, message, args);
    va_end(args);
    cosim_fmi2_log_sink(env, instance_name, status, category, buffer);
}
