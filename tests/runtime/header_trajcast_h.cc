#include "trajcast/trajcast.h"  // compiled alone: the header is self-contained
