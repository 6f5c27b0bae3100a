base: {colour: titanium_white
layers: []
