# A negative repeat of 60 digits.
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue, repeat: -777777777777777777777777777777777777777777777777777777777777}
