common: &c {colour: cobalt_blue}
base: {colour: titanium_white}
layers:
  - <<: *c
    component: stroma
