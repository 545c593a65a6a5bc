#include "trajcast/version.h" /* compiled alone, as C99 */

/* The numbers are integer constants a preprocessor and a C99 compiler can compare (this also
 * keeps the unit from being empty, which ISO C forbids). */
#if TRAJCAST_VERSION_MAJOR < 0 || TRAJCAST_VERSION_MINOR < 0 || TRAJCAST_VERSION_PATCH < 0
#error "trajcast/version.h: a negative version number"
#endif
typedef char trajcast_version_string_is_a_literal[sizeof(TRAJCAST_VERSION_STRING) > 5 ? 1 : -1];
