base: {colour: {mix: [titanium_white, cobalt_blue], ratio: 1.5}}
layers: []
