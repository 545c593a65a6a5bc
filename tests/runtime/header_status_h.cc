#include "trajcast/status.h"  // compiled alone: the header is self-contained
