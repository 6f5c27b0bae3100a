# A paragraph separator (U+2029) in a value.
base: {colour: titanium_white}
name: a b
layers: []
