#include "trajcast/extrapolate.h"  // compiled alone: the header is self-contained
