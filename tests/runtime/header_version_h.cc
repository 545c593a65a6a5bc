#include "trajcast/version.h"  // compiled alone: the generated header is self-contained
