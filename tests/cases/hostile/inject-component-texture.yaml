base: {colour: titanium_white}
layers:
  - {component: {texture: 'x"}#include "a.inc"//'}, colour: cobalt_blue}
