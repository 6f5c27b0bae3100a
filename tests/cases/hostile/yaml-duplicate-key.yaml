name: first
base: {colour: titanium_white}
name: second
layers: []
