# Three small items for tests and quick looks: two seeds of the minimal recipe and one of brown-12.
catalog: 1
name: tiny
recipes: [../minimal.yaml, ../brown-12.yaml]
order: grid
count: 3
axes:
  seed: [5, 6]
  layers: [2]
render: {width: 64, height: 64, quality: draft}
