base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {cornea_ior: 0.9}
