palette: {'x"}#include': '#ffffff'}
base: {colour: titanium_white}
layers: []
