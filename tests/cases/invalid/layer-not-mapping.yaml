base: {colour: titanium_white}
layers:
  - stroma
