#include <stdio.h>
#include <string.h>

#include "trajcast/trajcast.h"

int main(void) {
  static tc_forecaster fc;
  static uint8_t arena[1024] __attribute__((aligned(16)));
  static const uint8_t not_a_model[16] __attribute__((aligned(8))) = {12, 0, 0, 0, 'N', 'O', 'P', 'E'};
  size_t need = 0;
  if (tc_required_arena_bytes(not_a_model, 0, 1, &need) != TC_MODEL_EMPTY) return 1;
  if (tc_init(&fc, not_a_model, sizeof not_a_model, arena, sizeof arena, 1) != TC_MODEL_WRONG_IDENTIFIER) return 2;
  if (strcmp(tc_status_name(TC_OK), "ok") != 0) return 3;
  printf("consumer: linked trajcast::runtime, status API answers\n");
  return 0;
}
