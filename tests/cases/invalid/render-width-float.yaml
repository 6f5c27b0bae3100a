# A whole number written as a float.
base: {colour: titanium_white}
layers: []
render: {width: 256.0, height: 256}
