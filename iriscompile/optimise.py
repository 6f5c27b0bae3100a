"""Placeholder until the depth-group optimiser lands."""

def optimise(scene):
    return scene
