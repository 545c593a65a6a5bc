#include "trajcast/trajcast.h" /* compiled alone, as C99 */
