base: {colour: {mix: [titanium_white, cobalt_blue], ratio: -.inf}}
layers: []
