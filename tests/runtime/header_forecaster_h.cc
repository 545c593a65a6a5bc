#include "trajcast/forecaster.h"  // compiled alone: the header is self-contained
