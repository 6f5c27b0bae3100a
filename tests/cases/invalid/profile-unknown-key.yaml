base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry:
  profile:
    sclera: [[0, 12], [10, 11]]
    cornea_front: [[-3, 0.01], [0, 6]]
    cornea_back: [[-2.5, 0.01], [0, 5.8]]
    iris: [[0, 1.5], [0.2, 6]]
    lens: [[0, 1], [1, 1]]
