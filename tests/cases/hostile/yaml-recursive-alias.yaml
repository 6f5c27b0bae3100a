base: &b {colour: titanium_white, under: *b}
layers: []
