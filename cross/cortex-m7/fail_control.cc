// Positive control for scripts/cross-test cortex-m7: an image whose main fails with code 7, to
// prove that a failure inside qemu reaches the script as a non-zero exit status.
#include "cross/cortex-m7/semihost.h"

int main() {
  trajcast::semihost::Write("fail control: main returns 7\n");
  return 7;
}
