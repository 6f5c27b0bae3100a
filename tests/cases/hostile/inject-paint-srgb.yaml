palette: {my_white: '#fff"}'}
base: {colour: my_white}
layers: []
