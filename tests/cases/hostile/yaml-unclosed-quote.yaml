name: "minimal
base: {colour: titanium_white}
layers: []
