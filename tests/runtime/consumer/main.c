#include <stdio.h>
#include <string.h>

#include "trajcast/trajcast.h"

int main(void) {
  static tc_forecaster fc;
  static _Alignas(16) uint8_t arena[1024];
  static _Alignas(8) const uint8_t not_a_model[16] = {12, 0, 0, 0, 'N', 'O', 'P', 'E'};
  size_t need = 0;
  if (tc_required_arena_bytes(not_a_model, 0, 1, &need) != TC_MODEL_EMPTY) return 1;
  if (tc_init(&fc, not_a_model, sizeof not_a_model, arena, sizeof arena, 1) != TC_MODEL_WRONG_IDENTIFIER) return 2;
  if (strcmp(tc_status_name(TC_OK), "ok") != 0) return 3;
  /* The headers found and the library linked are one release. */
  if (strcmp(tc_version(), TRAJCAST_VERSION_STRING) != 0) {
    fprintf(stderr, "consumer: headers %s, library %s\n", TRAJCAST_VERSION_STRING, tc_version());
    return 4;
  }
  printf("consumer: linked trajcast::runtime %s, status API answers\n", tc_version());
  return 0;
}
