/* The few things the Rust side needs from SUNDIALS that bindgen cannot give it directly, or that differ
 * between SUNDIALS 6 and 7. Everything else is called through sundials-sys. */
#ifndef TENDON_SHIM_H
#define TENDON_SHIM_H

#include <sundials/sundials_context.h>

/* Length of the buffer that receives SUNDIALS' last error message. */
#define TENDON_MESSAGE_LEN 512

/* Create a SUNContext without MPI (SUNDIALS 6 takes a void* comm, 7 a SUNComm). Returns 0 on success. */
int tendon_context_create(SUNContext *ctx);

/* Write the SUNDIALS version of the library linked at run time, e.g. "6.4.1", NUL-terminated into
 * `buffer` of `len` bytes (no static storage, so any thread may call it). Returns 0 on success. */
int tendon_sundials_version(char *buffer, int len);

/* Route IDA's (resp. CVODE's) error messages into `buffer` (TENDON_MESSAGE_LEN bytes) instead of stderr,
 * so the Rust side can report them as typed errors. Returns the SUNDIALS flag of the call. */
int tendon_ida_capture_errors(void *ida_mem, char *buffer);
int tendon_cvode_capture_errors(void *cvode_mem, char *buffer);

#endif
