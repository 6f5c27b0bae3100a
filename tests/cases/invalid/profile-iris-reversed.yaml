# A custom profile whose iris is reversed: root first, margin last.
base: {colour: titanium_white}
layers: []
geometry:
  profile:
    sclera: [[2.4, 5.65], [12.5, 11.5], [24, 0.5]]
    cornea_front: [[0, 0], [2.5, 5.8]]
    cornea_back: [[0.55, 0], [2.6, 5.7]]
    iris: [[2.9, 6.0], [3.3, 2.0]]
