# A biometrics-style data set: 1,000 irises drawn at random over every axis.
# Expanding it takes a second or two; rendering it at 256 px preview takes a few hours on 2 cores.
catalog: 1
name: ds
description: One thousand irises for an iris-recognition test set, NIR included.
# The painted recipes only: minimal.yaml (two layers, the tutorial recipe) carries too few independent
# bits for a recognition set. In a 100-item draw every closest pair of different eyes involved it
# (Hamming distance 0.396 front, 0.400 oblique; >= 0.425 for every pair of the other recipes).
# `python bench/identity.py DIR` scores a built catalog.
recipes: [../brown-12.yaml, ../green-30.yaml, ../blue-50.yaml]
order: random
seed: 2024
count: 1000
nir: true
axes:
  seed: {from: 1, to: 1000000}
  paints:
    - {}
    - {cobalt_blue: viridian}
    - {burnt_umber: raw_umber, raw_sienna: yellow_ochre}
    - {cerulean_blue: '#5a8fb0'}
  style: [smeared, dit-dot, detail]
  pupil_diameter: {from: 2.5, to: 7.0, step: 0.25}
  layers: [6, 12, 24, all]
  view: [front, oblique]
  lighting: [studio, flat]
render: {width: 256, height: 256, quality: preview}
