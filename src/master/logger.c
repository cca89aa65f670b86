/* The variadic fmi2CallbackLogger of the deltafmu master (see logger.rs).
 *
 * Stable Rust cannot define C-variadic functions, so this shim formats the
 * FMU's printf-style message with vsnprintf (a first pass sizes the buffer,
 * so it cannot overflow) and hands the text to the Rust sink. NULL instance
 * names, categories and messages are tolerated (some FMUs pass NULL). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

extern void deltafmu_master_log_sink(void *env, const char *instance,
                                     unsigned int status, const char *category,
                                     const char *text);

void deltafmu_master_logger(void *env, const char *instance,
                            unsigned int status, const char *category,
                            const char *message, ...) {
  va_list args;
  int n;
  char *buffer;

  if (message == NULL) {
    deltafmu_master_log_sink(env, instance, status, category, "(null message)");
    return;
  }
  va_start(args, message);
  n = vsnprintf(NULL, 0, message, args);
  va_end(args);
  if (n < 0) {
    /* The format could not be processed: pass it through unformatted. */
    deltafmu_master_log_sink(env, instance, status, category, message);
    return;
  }
  buffer = malloc((size_t)n + 1);
  if (buffer == NULL) {
    deltafmu_master_log_sink(env, instance, status, category, message);
    return;
  }
  va_start(args, message);
  vsnprintf(buffer, (size_t)n + 1, message, args);
  va_end(args);
  deltafmu_master_log_sink(env, instance, status, category, buffer);
  free(buffer);
}
