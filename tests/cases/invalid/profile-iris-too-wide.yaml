# A custom profile whose root is too wide.
base: {colour: titanium_white}
layers: []
geometry:
  profile:
    sclera: [[2.4, 5.65], [12.5, 11.5], [24, 0.5]]
    cornea_front: [[0, 0], [2.5, 5.8]]
    cornea_back: [[0.55, 0], [2.6, 5.7]]
    iris: [[2.9, 2.0], [3.3, 9.0]]
