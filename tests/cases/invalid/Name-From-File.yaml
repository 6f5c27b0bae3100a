# The recipe has no name: the file name gives one, and that one is not valid.
base: {colour: titanium_white}
layers: []
