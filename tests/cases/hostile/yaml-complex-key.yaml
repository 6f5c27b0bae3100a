base: {colour: titanium_white}
? [a, b]
: 1
layers: []
