base: {colour: titanium_white}
layers:
  - {component: {file: "a.png\n#include \"x.inc\""}, colour: cobalt_blue}
