# C1 controls and DEL in a paint name key.
base: {colour: titanium_white}
palette:
  "\x9b31m\x7f": "#ffffff"
layers: []
