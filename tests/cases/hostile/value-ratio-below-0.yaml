base: {colour: {mix: [titanium_white, cobalt_blue], ratio: -0.1}}
layers: []
