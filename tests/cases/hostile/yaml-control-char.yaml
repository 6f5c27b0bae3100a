base: {colour: titanium_white}
name: "ab"
layers: []
