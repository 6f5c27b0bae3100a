base: {colour: titanium_white}
layers:
  - {component: stroma}
