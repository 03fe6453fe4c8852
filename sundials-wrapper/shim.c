#include "shim.h"

#include <stdio.h>
#include <string.h>

#include <sundials/sundials_config.h>
#include <sundials/sundials_version.h>
#include <idas/idas.h>
#include <cvodes/cvodes.h>

int tendon_context_create(SUNContext *ctx) {
#if SUNDIALS_VERSION_MAJOR >= 7
  return SUNContext_Create(SUN_COMM_NULL, ctx);
#else
  return SUNContext_Create(NULL, ctx);
#endif
}

int tendon_sundials_version(char *buffer, int len) {
  if (buffer == NULL || len < 1) {
    return -1;
  }
  return SUNDIALSGetVersion(buffer, len);
}

#if SUNDIALS_VERSION_MAJOR < 7
/* SUNDIALS 6: a per-solver error handler receives the message. */
static void record_message(int error_code, const char *module, const char *function, char *msg,
                           void *buffer) {
  (void)error_code;
  snprintf((char *)buffer, TENDON_MESSAGE_LEN, "%s/%s: %s", module, function, msg);
}
#endif

int tendon_ida_capture_errors(void *ida_mem, char *buffer) {
  buffer[0] = '\0';
#if SUNDIALS_VERSION_MAJOR < 7
  return IDASetErrHandlerFn(ida_mem, record_message, buffer);
#else
  (void)ida_mem;
  return 0; /* SUNDIALS 7 reports through the context's handler stack; the flag still reaches Rust. */
#endif
}

int tendon_cvode_capture_errors(void *cvode_mem, char *buffer) {
  buffer[0] = '\0';
#if SUNDIALS_VERSION_MAJOR < 7
  return CVodeSetErrHandlerFn(cvode_mem, record_message, buffer);
#else
  (void)cvode_mem;
  return 0;
#endif
}
