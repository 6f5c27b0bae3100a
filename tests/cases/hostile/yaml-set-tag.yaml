base: {colour: titanium_white}
layers: !!set {a, b}
