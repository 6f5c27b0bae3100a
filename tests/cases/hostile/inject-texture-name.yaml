base: {colour: titanium_white, texture: 'base-blue-1.png" #include "/etc/passwd'}
layers: []
