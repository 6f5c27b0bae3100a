base: {colour: !paint titanium_white}
layers: []
