/* The variadic fmi2CallbackLogger of the deltafmu master (see logger.rs).
 *
 * Stable Rust cannot define C-variadic functions, so this shim formats the
 * FMU's printf-style message with vsnprintf (a first pass sizes the buffer,
 * so it cannot overflow) and hands the text to the Rust sink. The sink is
 * reached through componentEnvironment, whose first field is the sink's
 * function pointer (so no Rust symbol needs to be exported by name); a NULL
 * environment drops the message. NULL instance names, categories and
 * messages are tolerated (some FMUs pass NULL). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*deltafmu_sink_fn)(void *env, const char *instance,
                                 unsigned int status, const char *category,
                                 const char *text);

/* The layout of the Rust `LogBuffer`'s leading field (#[repr(C)]). */
typedef struct {
  deltafmu_sink_fn sink;
} deltafmu_sink_holder;

static void emit(void *env, const char *instance, unsigned int status,
                 const char *category, const char *text) {
  if (env != NULL) {
    ((deltafmu_sink_holder *)env)->sink(env, instance, status, category, text);
  }
}

void deltafmu_master_logger(void *env, const char *instance,
                            unsigned int status, const char *category,
                            const char *message, ...) {
  va_list args;
  int n;
  char *buffer;

  if (env == NULL) {
    return;
  }
  if (message == NULL) {
    emit(env, instance, status, category, "(null message)");
    return;
  }
  va_start(args, message);
  n = vsnprintf(NULL, 0, message, args);
  va_end(args);
  if (n < 0) {
    /* The format could not be processed: pass it through unformatted. */
    emit(env, instance, status, category, message);
    return;
  }
  buffer = malloc((size_t)n + 1);
  if (buffer == NULL) {
    emit(env, instance, status, category, message);
    return;
  }
  va_start(args, message);
  vsnprintf(buffer, (size_t)n + 1, message, args);
  va_end(args);
  emit(env, instance, status, category, buffer);
  free(buffer);
}
