# The example catalog: 24 distinct irises from the three bundled paper recipes.
# `iriscompile catalog build recipes/catalogs/example.yaml -o build/catalog` (or `make catalog`),
# or expand it and run make: `iriscompile catalog expand ... -o DIR && make -C DIR -f build.mk -j2`.
catalog: 1
name: example
description: Brown, green and blue eyes, four seeds each, two pupil sizes.
recipes: [../brown-12.yaml, ../green-30.yaml, ../blue-50.yaml]
order: grid               # every combination: 3 recipes x 4 seeds x 2 pupils = 24 items
axes:
  seed: [11, 22, 33, 44]
  pupil_diameter: [3.5, 5.5]
render: {width: 192, height: 192, quality: preview}
