base: {colour: titanium_white}
